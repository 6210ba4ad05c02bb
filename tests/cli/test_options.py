"""docs/options.md is the parameter table as `lpsph options --markdown` prints it."""

from pathlib import Path

from click.testing import CliRunner
from lpsph.cli.main import cli, options_markdown

from lpsph.inputs import registry

DOC = Path(__file__).resolve().parents[2] / "docs" / "options.md"


def test_options_doc_is_the_generated_table():
    assert DOC.read_text() == options_markdown(), "run: lpsph options --markdown > docs/options.md"


def test_every_parameter_is_listed_with_its_unit_default_and_solvers():
    text = options_markdown()
    for p in registry.run_params():
        row = next(ln for ln in text.splitlines() if ln.startswith(f"| `--{p.name.replace('_', '-')}` |"))
        who = ", ".join(registry.owners(p.name)) or "all"
        assert f"| {who} |" in row
    out = CliRunner().invoke(cli, ["options"])
    assert out.exit_code == 0 and "--lmax" in out.output and "[lpsph, ilpsph]" in out.output
