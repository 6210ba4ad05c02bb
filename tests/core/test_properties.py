"""Property tests (hypothesis): the spec parser never fails with anything but a one-line
LpsphError; the grid neighbour search equals a brute-force O(N^2) search."""

import json
import re
import tempfile
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from lpsph import LpsphError
from lpsph.core.neighbors import build_grid, query
from lpsph.inputs.registry import run_params
from lpsph.sweep.spec import load_runs

# -- spec parser ------------------------------------------------------------------------------

_BARE = re.compile(r"^[A-Za-z0-9_-]+$")


def toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int | float):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    return "{" + ", ".join(f"{toml_key(k)} = {toml_value(x)}" for k, x in v.items()) + "}"


def toml_key(k: str) -> str:
    return k if _BARE.match(k) else json.dumps(k)


def to_toml(d: dict) -> str:
    """A minimal TOML writer: scalars first, then tables and arrays of tables."""
    head, tail = [], []
    for k, v in d.items():
        if isinstance(v, dict):
            tail.append(f"[{toml_key(k)}]")
            tail += [f"{toml_key(a)} = {toml_value(b)}" for a, b in v.items()]
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            for item in v:
                tail.append(f"[[{toml_key(k)}]]")
                tail += [f"{toml_key(a)} = {toml_value(b)}" for a, b in item.items()]
        else:
            head.append(f"{toml_key(k)} = {toml_value(v)}")
    return "\n".join(head + tail) + "\n"


PARAM_NAMES = [p.name for p in run_params()] + ["column_width", "tank_width", "particles_across"]
keys = st.one_of(st.sampled_from(PARAM_NAMES), st.text("abcdefghijklmnopqrstuvwxyz_", min_size=1,
                                                      max_size=8))
scalars = st.one_of(
    st.booleans(), st.integers(-5, 300), st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from(["0", "h", "2h", "inf", "3q", "wcsph", "pcisph", "lpsph", "ilpsph", "auto",
                     "0.3", "-1", "summation", "max", "free", "dirichlet", ""]),
    st.text(st.characters(min_codepoint=32, max_codepoint=126), max_size=6))
params = st.dictionaries(keys, scalars, max_size=5)
sweeps = st.dictionaries(keys, st.one_of(st.lists(scalars, max_size=3), scalars), max_size=2)
conds = st.dictionaries(keys, scalars, max_size=2)
specs = st.fixed_dictionaries(
    {"schema_version": st.one_of(st.just(1), st.just(1), scalars),
     "name": st.one_of(st.just("p"), st.text(st.characters(min_codepoint=32, max_codepoint=126),
                                             max_size=5)),
     "scene": st.sampled_from(["dam_break_2d", "hydrostatic_2d", "water_drop_3d", "nope"])},
    optional={"fixed": st.one_of(params, scalars), "sweep": st.one_of(sweeps, scalars),
              "exclude": st.lists(conds, max_size=2),
              "rule": st.lists(st.fixed_dictionaries({"when": conds}, optional={
                  "set": conds, "drop": st.lists(keys, max_size=2), "make": scalars}), max_size=2),
              "runs": st.lists(params, max_size=2), "quick": st.one_of(params, scalars),
              "convergence_at": st.one_of(st.lists(st.floats(-1, 2), max_size=2), scalars),
              "colour": scalars, "description": scalars})


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(specs)
def test_spec_parser_loads_or_one_line_error(d):
    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "s.toml"
        p.write_text(to_toml(d))
        try:
            runs = load_runs(p)
        except LpsphError as e:
            msg = str(e)
            assert msg and "\n" not in msg and msg.startswith(str(p))
            return
        assert runs and all(len(r.run_id) == 12 for r in runs)
        for quick in (False, True):  # the quick variant either loads or fails the same way
            try:
                load_runs(p, quick=quick)
            except LpsphError as e:
                assert "\n" not in str(e)


def test_writer_round_trips():
    import tomllib

    d = {"schema_version": 1, "name": "x", "fixed": {"t_end": 0.5, "lmax": "h"},
         "rule": [{"when": {"solver": "wcsph"}, "set": {"lmax": "0"}}], "sweep": {"eta": [0.01]}}
    assert tomllib.loads(to_toml(d)) == d


# -- neighbour search --------------------------------------------------------------------------

def brute(xs, r):
    d = xs[:, None, :] - xs[None, :, :]
    d2 = d[..., 0] ** 2 + d[..., 1] ** 2 + d[..., 2] ** 2
    return d2 < r * r, np.abs(np.sqrt(d2) - r) <= 1e-9 * max(r, 1.0)


@st.composite
def point_sets(draw):
    dim = draw(st.sampled_from([2, 3]))
    n = draw(st.integers(0, 60))
    scale = draw(st.sampled_from([1e-3, 1.0, 50.0]))
    coords = st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False)
    x = np.array(draw(st.lists(st.lists(coords, min_size=dim, max_size=dim), min_size=n,
                               max_size=n)), dtype=np.float64).reshape(n, dim) * scale
    if n and draw(st.booleans()):  # duplicates and points snapped to a lattice (cell faces)
        x = np.round(x / (0.25 * scale)) * (0.25 * scale)
    h = draw(st.floats(0.005, 1.0)) * scale
    max_cells = draw(st.sampled_from([None, 1, 7, 64]))
    x3 = np.zeros((n, 3))
    x3[:, :dim] = x
    return x3, h, max_cells


@settings(max_examples=100, deadline=None)
@given(point_sets())
def test_neighbour_search_equals_brute_force(case):
    x, h, max_cells = case
    r = 2.0 * h
    g = build_grid(x, r, max_cells=max_cells)
    xs = np.ascontiguousarray(x[g.order])
    assert sorted(g.order.tolist()) == list(range(x.shape[0]))
    nb = query(xs, xs, g, r, capacity=4)
    inside, borderline = brute(xs, r)
    for i in range(xs.shape[0]):
        got = np.zeros(xs.shape[0], bool)
        got[nb.idx[i, :nb.cnt[i]]] = True
        assert len(set(nb.idx[i, :nb.cnt[i]].tolist())) == nb.cnt[i]  # no duplicates
        differ = (got != inside[i]) & ~borderline[i]
        assert not differ.any(), (i, np.nonzero(differ)[0])
