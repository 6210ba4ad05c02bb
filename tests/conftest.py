import numpy as np
import pytest


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


def assert_one_line_spec_error(path, words):
    """load_runs(path) raises LpsphError in one line that names the file and every word."""
    from lpsph import LpsphError
    from lpsph.pipeline.spec import load_runs

    with pytest.raises(LpsphError) as e:
        load_runs(path)
    msg = str(e.value)
    assert "\n" not in msg and str(path) in msg
    for w in words:
        assert w in msg, msg
