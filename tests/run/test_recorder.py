"""The recorder's series (lpsph.run.recorder): both density-error definitions are in every
run, the two-sided one never below the compression-only one."""

from lpsph.inputs.config import resolve
from lpsph.run.simulate import simulate


def _run(**over):
    base = {"t_end": 2e-3, "resolution": "0.25", "dt": 1e-4, "solver": "ilpsph"}
    return simulate(resolve("dam_break_2d", {**base, **over}), None)



def test_abs_error_recorded():
    """Both error definitions are in every run; the two-sided one is never below the
    compression-only one."""
    ds = _run(solver="wcsph").dataset
    for v in ("density_error_abs_mean", "density_error_abs_max"):
        assert ds[v].attrs["units"] == "1"
    assert (ds["density_error_abs_mean"] >= ds["density_error_mean"] - 1e-15).all()
    assert (ds["density_error_abs_max"] >= ds["density_error_max"] - 1e-15).all()
    assert (ds["density_error_abs_mean"] > ds["density_error_mean"]).any()

