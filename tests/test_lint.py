"""ruff over the tree, so its rules (the banned imports among them) hold in every test run."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_ruff_clean():
    exe = shutil.which("ruff") or str(Path(sys.executable).with_name("ruff"))
    if not Path(exe).exists():
        pytest.skip("ruff is not installed (pip install -e '.[test]')")
    p = subprocess.run([exe, "check", "--no-cache", str(ROOT)], capture_output=True, text=True)
    assert p.returncode == 0, p.stdout[-3000:]
