import numpy as np
import pytest


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


def assert_one_line_spec_error(path, words):
    """load_runs(path) raises LpsphError in one line that names the file and every word."""
    from lpsph import LpsphError
    from lpsph.sweep.spec import load_runs

    with pytest.raises(LpsphError) as e:
        load_runs(path)
    msg = str(e.value)
    assert "\n" not in msg and str(path) in msg
    for w in words:
        assert w in msg, msg


@pytest.fixture(scope="session")
def run2d(tmp_path_factory):
    """A short i-LPSPH dam-break run with particle snapshots, shared by the snapshot, export
    and render tests: (snapshot file, result)."""
    from lpsph.inputs.config import resolve
    from lpsph.run.simulate import Outputs, simulate

    d = tmp_path_factory.mktemp("snap")
    cfg = resolve("dam_break_2d", {"solver": "ilpsph", "resolution": "0.3", "t_end": "0.01",
                                   "dt": "1e-3"})
    res = simulate(cfg, Outputs(d / "db.nc", snapshot_every=0.004))
    return d / "db.snapshots.nc", res
