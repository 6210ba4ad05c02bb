import shutil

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


# -- the pipeline tests' shared runs: what several modules read is made once per pytest run.
# A test that writes into one of these folders copies it first (tiny_swept_copy, or
# shutil.copytree into its tmp_path): the shared files stay as made.

@pytest.fixture(scope="session")
def tiny_swept(tmp_path_factory):
    """tests.pipeline.runfiles.tiny_sweep (WCSPH and i-LPSPH, experiment fig5_2d) once per
    run: (spec, results, the sweep's output). Read only."""
    from tests.pipeline.runfiles import tiny_sweep

    return tiny_sweep(tmp_path_factory)


@pytest.fixture
def tiny_swept_copy(tiny_swept, tmp_path):
    """The session's tiny sweep with its results folder copied into this test's tmp_path,
    for a test that writes tables, figures, a report or foreign files into it."""
    spec, results, out = tiny_swept
    shutil.copytree(results, tmp_path / "res")
    return spec, tmp_path / "res", out


@pytest.fixture(scope="session")
def published_world(tmp_path_factory):
    """results/, specs/, records/ and a README copy (tests.pipeline.published.make_world),
    shared by the publish and compare tests."""
    from tests.pipeline.published import make_world

    return make_world(tmp_path_factory.mktemp("publish"))


@pytest.fixture(scope="session")
def published_page(published_world):
    """The page published from published_world (dated DATE, with the README's claims
    block). Read only."""
    from tests.pipeline.published import publish_world

    out = published_world["base"] / "site"
    publish_world(published_world, out)
    return out


# -- LPSPH_JIT_REPORT=DIR: at the end of a pytest process, one file per process in DIR with
# every numba kernel of lpsph and its signatures (compiled here or loaded from the cache), to
# find kernels that the tests make compile for more types than the runs need

def _lpsph_dispatchers():
    import gc

    from numba.core.dispatcher import Dispatcher

    for obj in gc.get_objects():
        try:
            if isinstance(obj, Dispatcher) and obj.py_func.__module__.startswith("lpsph"):
                yield obj
        except ReferenceError:  # a weak proxy whose object is gone
            continue


def pytest_sessionfinish(session):
    import json
    import os

    out = os.environ.get("LPSPH_JIT_REPORT")
    if not out:
        return
    rows = {f"{d.py_func.__module__}.{d.py_func.__qualname__}":
            {"signatures": [str(s) for s in d.signatures],
             "cache_hits": sum(d._cache_hits.values()),
             "cache_misses": sum(d._cache_misses.values())}
            for d in _lpsph_dispatchers()}
    worker = os.environ.get("PYTEST_XDIST_WORKER", "main")
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, f"jit-{worker}.json"), "w") as f:
        json.dump(rows, f, indent=1, sort_keys=True)


def pytest_collection_modifyitems(config, items):
    """The tests marked fresh_process last: their processes load the kernels from numba's
    cache, which the tests in this one fill first (on a cold cache they compiled them
    again, each process for itself). The order is stable otherwise, the same in every
    pytest-xdist worker."""
    items.sort(key=lambda item: item.get_closest_marker("fresh_process") is not None)
