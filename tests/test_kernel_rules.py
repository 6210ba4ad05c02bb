"""The rules every numba kernel of the package keeps, checked over all of them.

* A kernel takes at most 10 arguments: neighbour lists, wall data and constants travel as
  the named bundles of ``lpsph.core.bundles``.
* Every kernel has a NumPy, brute-force or analytic reference test. ``REFERENCES`` names,
  for each kernel, the test and the call chain that reaches it: ``"FILE::TEST"`` when the
  test calls the kernel by name, ``"FILE::TEST > a > b"`` when the test calls ``a``, whose
  source calls ``b``, whose source calls the kernel (an inline helper through the kernel it
  is part of, a private kernel through its wrapper). A kernel without an entry, an entry for
  a kernel that no longer exists and a link of a chain that does not call the next all fail.
* The solver modules call the core's kernels only through the wrappers (``solvers/base.py``,
  the predictor's in ``solvers/iterative.py``, the wall models of ``solvers/walls.py``), and
  no module outside the core spells out the state's neighbour arrays.
"""

from __future__ import annotations

import ast
import importlib
import inspect
import re
import textwrap
from functools import cache
from pathlib import Path

import pytest
from numba.core.dispatcher import Dispatcher

ROOT = Path(__file__).resolve().parents[1]
MAX_ARGS = 10

_REFS = "tests/core/test_kernel_refs.py"
_SPH = "tests/core/test_sph.py::test_density_and_pressure_match_numpy"
_SPLINE = f"{_REFS}::test_cubic_spline_matches_its_formula"
_BINNING = "tests/core/test_neighbors.py::test_grid_binning_kernels_match_numpy"
_STEP = f"{_REFS}::test_norms_energy_and_finiteness_match_numpy"
_LP = f"{_REFS}::test_lp_pressure_matches_brute_force > lpsph.solvers.lpsph.lp_pressure"
_JACOBI = "tests/solvers/test_solver_kernel_refs.py::test_jacobi_coefficient_update_and_unsolved_match_numpy"
_WALL_TERM = "tests/solvers/test_walls.py::test_pressure_accel_wall_term_matches_numpy"
_FRONT = "tests/studies/test_validation.py::test_height_and_front_kernels"
_PAIRS = "tests/solvers/test_pairs.py"
_PAIR_PASSES = f"{_PAIRS}::test_pair_passes_match_the_recomputing_passes"
_DFSPH_WARM = "tests/solvers/test_solver_kernel_refs.py::test_dfsph_warm_start_kernels_match_numpy"
_SHIFT = "tests/solvers/test_shifting.py::test_shifting_kernels_match_numpy"
_PERIODIC_CELLS = ("tests/core/test_periodic.py::test_periodic_search_matches_kdtree"
                   " > lpsph.core.periodic.query_periodic")

REFERENCES = {
    # kernels.py: the cubic spline
    "lpsph.core.kernels.w_cubic": f"{_SPLINE} > lpsph.core.kernels.kernel_w > lpsph.core.kernels._w_array",
    "lpsph.core.kernels.f_cubic": f"{_SPLINE} > lpsph.core.kernels.kernel_grad > lpsph.core.kernels._f_array",
    "lpsph.core.kernels._w_array": f"{_SPLINE} > lpsph.core.kernels.kernel_w",
    "lpsph.core.kernels._f_array": f"{_SPLINE} > lpsph.core.kernels.kernel_grad",
    "lpsph.core.kernels.w_cubic_r2": "tests/core/test_kernels.py::test_w_cubic_r2_equals_w_cubic",
    "lpsph.core.kernels.f_cubic_r2": "tests/core/test_kernels.py::test_f_cubic_r2_equals_f_cubic",
    # neighbors.py: the grid and the searches (against scipy's cKDTree)
    "lpsph.core.neighbors._bounds": _BINNING,
    "lpsph.core.neighbors._cell_keys": _BINNING,
    "lpsph.core.neighbors._counting_sort": _BINNING,
    "lpsph.core.neighbors._exclusive_scan": _BINNING,
    "lpsph.core.neighbors._max": _BINNING,
    "lpsph.core.neighbors._cell_ranges": "tests/core/test_neighbors.py::test_gather_and_distances_match_numpy",
    "lpsph.core.neighbors.append_row":
        "tests/core/test_neighbors.py::test_gather_and_distances_match_numpy > lpsph.core.neighbors._cell_ranges",
    "lpsph.core.neighbors.candidate_count": "tests/core/test_neighbors.py::test_gather_and_distances_match_numpy",
    "lpsph.core.neighbors._gather": "tests/core/test_neighbors.py::test_gather_and_distances_match_numpy",
    "lpsph.core.neighbors.squared_distances":
        "tests/core/test_neighbors.py::test_gather_and_distances_match_numpy",
    "lpsph.core.neighbors._position": "tests/core/test_neighbors.py::test_gather_and_distances_match_numpy",
    "lpsph.core.neighbors._query_cells": "tests/core/test_neighbors.py::test_random_points_match_kdtree"
                                         " > tests/core/test_neighbors.py::_pairs_lpsph"
                                         " > lpsph.core.neighbors.neighbor_lists"
                                         " > lpsph.core.neighbors.query_sorted",
    "lpsph.core.neighbors._query_cells_csr": "tests/core/test_neighbors.py::"
                                             "test_aligned_grids_per_cell_and_compressed_queries_match_point_scan"
                                             " > lpsph.core.neighbors.query_sorted_csr",
    "lpsph.core.neighbors._query_csr": "tests/core/test_neighbors.py::"
                                       "test_query_points_outside_target_box_and_regrow"
                                       " > lpsph.core.neighbors.query",
    # periodic.py: the wrap and the periodic search (against NumPy and scipy's cKDTree)
    "lpsph.core.periodic.wrap_positions": "tests/core/test_periodic.py::test_wrap_positions_matches_numpy",
    "lpsph.core.periodic._periodic_keys": "tests/core/test_periodic.py::test_periodic_keys_match_numpy",
    "lpsph.core.periodic._query_periodic": "tests/core/test_periodic.py::test_periodic_search_matches_kdtree"
                                           " > lpsph.core.periodic.query_periodic",
    # the per-cell search of a point set against itself, and its inlined helpers
    "lpsph.core.periodic._query_periodic_cells": _PERIODIC_CELLS,
    "lpsph.core.periodic._periodic_ranges": f"{_PERIODIC_CELLS} > lpsph.core.periodic._query_periodic_cells",
    "lpsph.core.periodic._neighbour_cell": f"{_PERIODIC_CELLS} > lpsph.core.periodic._query_periodic_cells"
                                           " > lpsph.core.periodic._periodic_ranges",
    # sph.py: the shared operators
    "lpsph.core.sph.pair_offset": f"{_SPH} > lpsph.core.sph.density_summation",
    "lpsph.core.sph.pressure_coef": f"{_SPH} > lpsph.core.sph.pressure_accel",
    "lpsph.core.sph.over_rho2": f"{_SPH} > lpsph.core.sph.pressure_accel",
    "lpsph.core.sph.over_rho2_into": f"{_PAIR_PASSES} > lpsph.solvers.pairs.pressure_over_rho2",
    "lpsph.core.sph.artificial_viscosity_coef": f"{_REFS}::test_viscosity_accel_forms_match_pair_sum"
                                                 " > lpsph.core.sph.viscosity_accel",
    "lpsph.core.sph.density_summation": _SPH,
    "lpsph.core.sph.density_shepard": "tests/core/test_sph.py::"
                                      "test_shepard_density_smooths_the_free_surface_deficit_without_cancelling_it",
    "lpsph.core.sph.boundary_psi": f"{_REFS}::test_boundary_psi_matches_direct_sum",
    "lpsph.core.sph.viscosity_accel": f"{_REFS}::test_viscosity_accel_forms_match_pair_sum",
    "lpsph.core.sph.viscosity_accel_morris": f"{_REFS}::test_viscosity_accel_forms_match_pair_sum",
    "lpsph.core.sph.pressure_accel": _WALL_TERM,
    "lpsph.core.sph.pressure_predict": f"{_REFS}::test_pressure_predict_is_the_force_and_the_predictor",
    "lpsph.core.sph.wall_pressure_term": f"{_WALL_TERM} > lpsph.core.sph.pressure_accel",
    "lpsph.solvers.walls.wall_pressure_adami": "tests/solvers/test_walls.py::"
                                               "test_adami_wall_pressure_matches_numpy",
    "lpsph.core.wall_velocity.wall_ghost_velocity":
        "tests/core/test_wall_velocity.py::test_wall_ghost_velocity_matches_numpy",
    "lpsph.core.wall_velocity.viscosity_wall_morris":
        "tests/core/test_wall_velocity.py::test_viscosity_wall_morris_matches_numpy",
    "lpsph.core.wall_velocity.wall_velocity_divergence":
        "tests/core/test_wall_velocity.py::test_wall_velocity_divergence_matches_numpy",
    "lpsph.solvers.walls.transpose_csr": f"{_REFS}::test_transpose_csr_matches_a_dense_transpose",
    # (against the two passes, each with its NumPy reference)
    "lpsph.solvers.wcsph.wcsph_accel": "tests/core/test_verlet.py::test_fused_wcsph_forces_equal_the_two_passes",
    "lpsph.core.sph.density_error": f"{_REFS}::test_density_error_and_its_norms_match_numpy",
    "lpsph.core.sph.error_norms": f"{_REFS}::test_density_error_and_its_norms_match_numpy",
    "lpsph.core.sph.abs_error_norms": f"{_REFS}::test_abs_error_norms_match_numpy",
    "lpsph.core.sph.euler_update": f"{_REFS}::test_euler_and_predictor_updates_match_numpy",
    "lpsph.core.sph.fill_rows": f"{_REFS}::test_euler_and_predictor_updates_match_numpy",
    "lpsph.core.sph.predict_update": f"{_REFS}::test_euler_and_predictor_updates_match_numpy",
    "lpsph.core.sph.kinetic_energy": _STEP,
    "lpsph.core.sph.max_norm": _STEP,
    "lpsph.core.sph.max_norm_sum": _STEP,
    "lpsph.run.guards.all_finite": _STEP,
    "lpsph.run.guards.inside_domain": f"{_REFS}::test_inside_domain_count_on_many_rows",
    "lpsph.run.guards.wall_penetrations": "tests/solvers/test_walls.py::"
                                        "test_wall_clamp_acts_past_the_clamp_depth_against_numpy",
    # state.py, surface.py
    "lpsph.core.state.max_displacement2": f"{_REFS}::test_max_displacement_and_in_place_permutation_match_numpy",
    "lpsph.core.state._permute_inplace": f"{_REFS}::test_max_displacement_and_in_place_permutation_match_numpy",
    "lpsph.core.surface._dijkstra": f"{_REFS}::test_surface_distance_dijkstra_matches_scipy",
    # the solvers' own kernels
    "lpsph.solvers.wcsph.tait": "tests/solvers/test_solver_kernel_refs.py::test_tait_matches_numpy",
    "lpsph.solvers.wcsph.tait_signed": "tests/solvers/test_solver_kernel_refs.py::test_tait_matches_numpy",
    "lpsph.solvers.pcisph.pcisph_update_pressure": "tests/solvers/test_solver_kernel_refs.py::"
                                                   "test_pcisph_pressure_update_matches_numpy",
    "lpsph.solvers.iisph.diagonal_sums": "tests/solvers/test_iisph_dfsph.py::test_aii_and_alpha_match_numpy"
                                         " > tests/solvers/test_iisph_dfsph.py::_setup"
                                         " > lpsph.solvers.iisph.IISPH.diagonal",
    "lpsph.solvers.iisph.density_rate": "tests/solvers/test_iisph_dfsph.py::test_density_rate_matches_numpy",
    "lpsph.solvers.pairs.row_offsets": f"{_PAIRS}::test_row_offsets_and_the_store_follow_the_lists",
    "lpsph.solvers.pairs.density_diagonal": f"{_PAIRS}::test_density_diagonal_matches_numpy",
    "lpsph.solvers.pairs.pressure_over_rho2": _PAIR_PASSES,
    "lpsph.solvers.pairs.pressure_pairs": _PAIR_PASSES,
    "lpsph.solvers.pairs.rate_pairs": _PAIR_PASSES,
    "lpsph.solvers.dfsph.warm_start": _DFSPH_WARM,
    "lpsph.solvers.dfsph.advected_excess": _DFSPH_WARM,
    "lpsph.solvers.dfsph.wall_gravity_rate": _DFSPH_WARM,
    "lpsph.solvers.dfsph.masked_density_error": _DFSPH_WARM,
    "lpsph.solvers.iisph.jacobi_coefficient": _JACOBI,
    "lpsph.solvers.iisph.jacobi_update": _JACOBI,
    "lpsph.solvers.iisph.clear_unsolved": _JACOBI,
    "lpsph.solvers.lpsph._radii": f"{_REFS}::test_radii_match_numpy",
    "lpsph.solvers.lpsph._lp_pressure": _LP,
    "lpsph.solvers.lpsph._ball_sum": f"{_LP} > lpsph.solvers.lpsph._lp_pressure",
    "lpsph.solvers.lpsph._increment": "tests/solvers/test_solver_kernel_refs.py::"
                                      "test_lpsph_increment_matches_numpy",
    "lpsph.solvers.pbf.pbf_lambda": "tests/solvers/test_pbf.py::test_pbf_lambda_and_displacement_match_numpy",
    "lpsph.solvers.pbf.pbf_displacement": "tests/solvers/test_pbf.py::"
                                          "test_pbf_lambda_and_displacement_match_numpy",
    "lpsph.solvers.pbf.pbf_apply": "tests/solvers/test_pbf.py::test_pbf_apply_matches_numpy",
    # solvers/shifting.py: particle shifting (against a brute-force NumPy sum)
    "lpsph.solvers.shifting.concentration": _SHIFT,
    "lpsph.solvers.shifting.shift_positions": _SHIFT,
    "lpsph.solvers.shifting.tensile": f"{_SHIFT} > lpsph.solvers.shifting.shift_positions",
    # run/probes.py (against exact fields and hand-counted columns)
    "lpsph.run.probes.shepard_pressure": "tests/studies/test_validation.py::"
                                         "test_shepard_pressure_reads_linear_field_and_nan_outside",
    "lpsph.run.probes.column_height": _FRONT,
    "lpsph.run.probes.connected_front": _FRONT,
}


def _module_names() -> list[str]:
    names = []
    for path in sorted((ROOT / "lpsph").rglob("*.py")):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        names.append(".".join(parts))
    return names


@cache
def _kernels() -> dict[str, Dispatcher]:
    """Every numba dispatcher defined in a module of lpsph/, by qualified name."""
    out = {}
    for name in _module_names():
        mod = importlib.import_module(name)
        for attr, obj in vars(mod).items():
            if isinstance(obj, Dispatcher) and obj.py_func.__module__ == name:
                out[f"{name}.{attr}"] = obj
    return out


def test_the_enumeration_finds_the_kernels():
    k = _kernels()
    assert len(k) > 50
    assert {"lpsph.core.sph.density_summation", "lpsph.core.kernels.w_cubic",
            "lpsph.solvers.lpsph._ball_sum", "lpsph.run.probes.shepard_pressure"} <= set(k)


@pytest.mark.parametrize("name", sorted(_kernels()))
def test_no_kernel_takes_more_than_ten_arguments(name):
    params = inspect.signature(_kernels()[name].py_func).parameters
    assert len(params) <= MAX_ARGS, f"{name} takes {len(params)} arguments: {', '.join(params)}"


# -- reference tests ---------------------------------------------------------------------------

def _called_names(node: ast.AST) -> set[str]:
    """The names a function body calls (``f(...)`` and ``x.f(...)`` both give f)."""
    out = set()
    for n in ast.walk(node):
        if isinstance(n, ast.Call):
            if isinstance(n.func, ast.Name):
                out.add(n.func.id)
            elif isinstance(n.func, ast.Attribute):
                out.add(n.func.attr)
    return out


@cache
def _test_functions(path: str) -> dict[str, ast.FunctionDef]:
    tree = ast.parse((ROOT / path).read_text())
    return {n.name: n for n in tree.body if isinstance(n, ast.FunctionDef)}


def _library_function(dotted: str):
    """The function (or method) at a dotted path of the package."""
    parts = dotted.split(".")
    for cut in range(len(parts) - 1, 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        for p in parts[cut:]:
            obj = getattr(obj, p)
        return obj
    raise ImportError(dotted)


def _calls(link: str) -> set[str]:
    """The names the function at ``link`` (``FILE::NAME`` or a dotted library path) calls."""
    if "::" in link:
        path, name = link.split("::")
        fns = _test_functions(path)
        assert name in fns, f"no function {name} in {path}"
        return _called_names(fns[name])
    obj = _library_function(link)
    obj = getattr(obj, "py_func", obj)
    return _called_names(ast.parse(textwrap.dedent(inspect.getsource(obj))))


def test_every_kernel_has_a_reference_test():
    kernels = set(_kernels())
    missing = sorted(kernels - set(REFERENCES))
    stale = sorted(set(REFERENCES) - kernels)
    assert not missing, f"kernels without a reference test (add one and its REFERENCES entry): {missing}"
    assert not stale, f"REFERENCES entries for kernels that do not exist: {stale}"


@pytest.mark.parametrize("kernel", sorted(REFERENCES))
def test_each_reference_chain_reaches_its_kernel(kernel):
    links = [s.strip() for s in REFERENCES[kernel].split(">")]
    assert "::" in links[0] and links[0].split("::")[1].startswith("test_"), links[0]
    targets = links[1:] + [kernel]
    for link, target in zip(links, targets, strict=True):
        name = target.split("::")[-1].rsplit(".", 1)[-1]
        assert name in _calls(link), f"{link} does not call {name}"


# -- the wrappers are the kernels' only callers in the solvers -----------------------------------

WRAPPER_MODULES = {"base.py", "iterative.py", "walls.py", "__init__.py"}


def _is_kernel_def(fn: ast.FunctionDef) -> bool:
    """A function compiled by numba (decorated with njit or pjit, possibly called)."""
    for d in fn.decorator_list:
        f = d.func if isinstance(d, ast.Call) else d
        if isinstance(f, ast.Name) and f.id in ("njit", "pjit"):
            return True
    return False


def test_solver_modules_call_core_kernels_only_through_wrappers():
    """No Python code in a solver module (its numba kernels aside, which may use the core's
    inline pair helpers) calls a kernel of lpsph.core: it calls the wrappers of base.py."""
    core = {id(d) for q, d in _kernels().items() if q.startswith("lpsph.core.")}
    offenders = []
    for path in sorted((ROOT / "lpsph" / "solvers").glob("*.py")):
        if path.name in WRAPPER_MODULES:
            continue
        mod = importlib.import_module(f"lpsph.solvers.{path.stem}")
        for fn in ast.walk(ast.parse(path.read_text())):
            if not isinstance(fn, ast.FunctionDef) or _is_kernel_def(fn):
                continue
            for call in ast.walk(fn):
                if not isinstance(call, ast.Call):
                    continue
                f = call.func
                if isinstance(f, ast.Name):
                    target = getattr(mod, f.id, None)
                elif isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name):
                    target = getattr(getattr(mod, f.value.id, None), f.attr, None)
                else:
                    continue
                if id(target) in core:
                    offenders.append(f"{path.name}:{call.lineno} {ast.unparse(f)}")
    assert not offenders, f"core kernels called outside the wrappers: {offenders}"


def test_no_module_outside_the_core_spells_out_the_neighbour_arrays():
    """The lists travel as bundles: ``state.nf``, ``state.walls(...)``; their arrays
    (``.nf.idx``, ``.nb.start``, ...) are read only in lpsph/core and the wall models."""
    raw = re.compile(r"\.(nf|nb|wf)\.(idx|cnt|start)\b")
    offenders = []
    for path in sorted((ROOT / "lpsph").rglob("*.py")):
        rel = path.relative_to(ROOT).as_posix()
        if rel.startswith("lpsph/core/") or rel == "lpsph/solvers/walls.py":
            continue
        for k, line in enumerate(path.read_text().splitlines(), 1):
            if raw.search(line):
                offenders.append(f"{rel}:{k}")
    assert not offenders, offenders
