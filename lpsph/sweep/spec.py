"""Experiment specs: declarative TOML, validated when loaded, expanded into runs.

A spec names one scene and the runs of one table or figure::

    schema_version = 1
    name = "table1"                  # results/runs/<name>/
    description = "..."
    scene = "dam_break_2d"
    convergence_at = [0.0]           # [s] optional: record the error inside these steps

    [fixed]                          # run or scene parameters shared by every run
    t_end = 4.0
    [sweep]                          # axes (lists); the runs are their cartesian product
    solver = ["wcsph", "lpsph"]
    lmax = ["0", "h", "2h"]
    [[exclude]]                      # a combination matching every key is not expanded
    solver = "wcsph"
    lmax = "2h"
    [[rule]]                         # when every key matches, set these values
    when = { solver = "wcsph" }      # (duplicates produced by a rule are expanded once)
    set = { lmax = "0" }
    [[runs]]                         # or/and explicit runs: overrides on top of [fixed]
    solver = "lpsph"
    lmax = "h"
    label = "LPSPH h"                # optional display label
    [[variant]]                      # optional: every run again with these values laid over
    particle_radius = "h"            # [fixed] and [sweep] (a [[runs]] entry's own keys win);
                                     # no variants: each run once; an empty [[variant]]: as is
    [output]                         # optional: what the runs write besides the time series
    snapshot_every = 0.1             # [s] particle snapshots (<run id>.snapshots.nc)
    frames = [0.0, 0.5, 1.0]         # [s] the frames a figure shows (display only)
    [quick]                          # the quick variant: replaces fixed/sweep values
    t_end = 0.2                      # (a list replaces a sweep axis; scene,
    resolution = "0.5"               # convergence_at, runs and [quick.output] keys
                                     # replace theirs too)

Every value is checked with the parameter table (the common parameters and every solver's
own options, ``lpsph.inputs.registry``) when the spec is loaded; any error is one line naming
the file, the key and the allowed values. A solver's own option (lmax, relaxation, ...) applies
to the runs of the solvers that have it and is left out of the others' runs, so one [fixed]
table or sweep axis can serve runs of several solvers.

A number may instead be read from the paper's Table 2: ``dt = { paper_table2 = "dt_s" }``
(docs/specs.md). Each run's id hashes its resolved config (``run_id``); ``frames`` only
chooses which snapshots a figure shows: it is stored in the run files' ``frames`` attribute,
not hashed, and a sweep refreshes the attribute of cached runs when it changes.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from lpsph import LpsphError
from lpsph.inputs.config import RunConfig, resolve
from lpsph.inputs.registry import param_index
from lpsph.run.provenance import provenance

SCHEMA_VERSION = 1
TOP_KEYS = ("schema_version", "name", "description", "scene", "convergence_at", "fixed",
            "sweep", "exclude", "rule", "runs", "variant", "output", "quick")
OUTPUT_KEYS = ("snapshot_every", "frames")
RULE_KEYS = ("when", "set", "drop")
QUICK_EXTRA = ("scene", "convergence_at", "runs", "variant", "output")
_NAME_RE = re.compile(r"^[A-Za-z0-9_.-]+$")
_SCALAR = (str, int, float, bool)


@dataclass(frozen=True)
class RunSpec:
    """One expanded run: the experiment it belongs to, its resolved config and its id."""

    experiment: str
    config: RunConfig
    run_id: str
    label: str
    convergence_at: tuple[float, ...] = ()
    quick: bool = False
    varying: dict = field(default_factory=dict)  # the parameters that differ between runs
    snapshot_every: float | None = None  # [s] particle snapshots ([output]); None: none
    frames: tuple[float, ...] = ()  # [s] frames a figure shows ([output]; not hashed)
    index: int = 0  # the run's place in the expanded spec (figure order; not hashed)

    def attrs(self) -> dict:
        """Attributes stored in the run's NetCDF file (with ``provenance()``, which a failure
        record, written without a run, needs too)."""
        a = {"experiment": self.experiment, "run_id": self.run_id, "label": self.label,
             "quick": int(self.quick),
             "convergence_at": json.dumps(list(self.convergence_at)), **provenance()}
        if self.snapshot_every is not None:
            a["frames"] = json.dumps(list(self.frames))
            a["run_index"] = self.index
        return a


@dataclass
class Spec:
    path: Path
    name: str
    description: str
    scene: str
    fixed: dict
    sweep: dict
    exclude: list
    rules: list
    runs: list
    convergence_at: tuple[float, ...]
    quick: bool
    snapshot_every: float | None = None
    frames: tuple[float, ...] = ()
    variants: list = field(default_factory=lambda: [{}])  # [[variant]] value tables


def run_id(cfg: RunConfig, convergence_at=(), quick: bool = False,
           snapshot_every: float | None = None) -> str:
    """12 hex digits of sha256 over the canonical JSON of the resolved run: every parameter of
    the resolved config, each at its value (defaults included), plus the convergence times,
    the quick flag and ``snapshot_every`` when set. A run made before a parameter existed or
    before a default changed therefore has another id (and a sweep also compares a cached
    run's stored config with the resolved one: lpsph.sweep.runner)."""
    d = cfg.to_dict()
    if convergence_at:
        d["convergence_at"] = [float(t) for t in convergence_at]
    if quick:
        d["quick"] = True
    if snapshot_every is not None:
        d["snapshot_every"] = float(snapshot_every)
    text = json.dumps(d, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:12]


class _Checker:
    def __init__(self, path: Path):
        self.path = path

    def fail(self, msg: str):
        raise LpsphError(f"{self.path}: {msg}")

    def table(self, obj, key: str) -> dict:
        if not isinstance(obj, dict):
            self.fail(f"{key} must be a table, got {type(obj).__name__}")
        return obj

    def tables(self, obj, key: str) -> list:
        if not isinstance(obj, list) or not all(isinstance(t, dict) for t in obj):
            self.fail(f"{key} must be an array of tables ([[{key}]])")
        return obj

    def keys(self, d: dict, allowed, where: str) -> None:
        for k in d:
            if k not in allowed:
                self.fail(f"unknown key {k!r} in {where}; allowed: {', '.join(allowed)}")

    def times(self, obj, key: str) -> tuple[float, ...]:
        if not isinstance(obj, list) or not all(
                isinstance(t, int | float) and not isinstance(t, bool) and t >= 0 for t in obj):
            self.fail(f"{key} must be a list of non-negative times in seconds, got {obj!r}")
        return tuple(float(t) for t in obj)

    def interval(self, obj, key: str) -> float:
        if isinstance(obj, str):
            try:
                obj = float(obj)
            except ValueError:
                pass
        if (not isinstance(obj, int | float) or isinstance(obj, bool)
                or not (0 < obj < float("inf"))):
            self.fail(f"{key} must be a positive number of seconds, got {obj!r}")
        return float(obj)

    def output(self, obj, key: str) -> dict:
        """Check an [output] table; return its validated values."""
        self.keys(self.table(obj, key), OUTPUT_KEYS, f"[{key}]")
        out = {}
        if "snapshot_every" in obj:
            out["snapshot_every"] = self.interval(obj["snapshot_every"], f"{key}.snapshot_every")
        if "frames" in obj:
            out["frames"] = self.times(obj["frames"], f"{key}.frames")
        return out


def _param_names(scene: str) -> dict:
    from lpsph.inputs.scenes import SCENES

    names = dict(param_index())
    if scene in SCENES:
        names.update(SCENES[scene].params)
    return names


PAPER_KEY = "paper_table2"


@dataclass(frozen=True)
class PaperValue:
    """A value read from the paper's Table 2 when the run is expanded: the number in
    ``column`` of the row of the run's scene (the table's case) and solver (its method)."""

    column: str

    def __str__(self) -> str:
        return "paper"


def _paper_ref(c: _Checker, names: dict, key: str, value: dict, where: str) -> PaperValue:
    """Check a { paper_table2 = COLUMN } value of a number parameter."""
    from lpsph.inputs.paper import read_paper

    if set(value) != {PAPER_KEY} or not isinstance(value[PAPER_KEY], str):
        c.fail(f"{where}.{key}: a table value must be {{ {PAPER_KEY} = \"COLUMN\" }}, got "
               f"{value!r}")
    cols = [k for k in read_paper("table2").columns if k not in ("case", "method")]
    if value[PAPER_KEY] not in cols:
        c.fail(f"{where}.{key}: {PAPER_KEY} column {value[PAPER_KEY]!r} is not in the paper's "
               f"Table 2; allowed: {', '.join(cols)}")
    if getattr(names[key], "kind", None) is not float:
        c.fail(f"{where}.{key}: only a number parameter can take a value from the paper's "
               "Table 2")
    return PaperValue(value[PAPER_KEY])


def _paper_values(c: _Checker, scene: str, values: dict, defaults: dict) -> dict:
    """values with every PaperValue replaced by the paper's number for the run's scene and
    solver."""
    if not any(isinstance(v, PaperValue) for v in values.values()):
        return values
    from lpsph.inputs.paper import paper_number

    solver = values.get("solver", defaults["solver"])
    out = dict(values)
    for k, v in values.items():
        if isinstance(v, PaperValue):
            out[k] = paper_number("table2", v.column, scene, solver)
            if not math.isfinite(out[k]):
                c.fail(f"{k} = {{ {PAPER_KEY} = {v.column!r} }}: the paper's Table 2 has no "
                       f"{v.column} for solver {solver} in {scene}")
    return out


def _norm(c: _Checker, names: dict, key: str, value, where: str):
    """Parse one parameter value (for comparison and validation)."""
    if key not in names:
        c.fail(f"unknown parameter {key!r} in {where}; allowed: {', '.join(sorted(names))}")
    if isinstance(value, dict):
        return _paper_ref(c, names, key, value, where)
    if not isinstance(value, _SCALAR):
        c.fail(f"{where}.{key} must be a string, number or boolean, got {type(value).__name__}")
    return names[key].parse(value, f"{c.path} [{where}]")


def _check_params(c: _Checker, names: dict, d: dict, where: str, lists: bool = False) -> dict:
    out = {}
    for k, v in d.items():
        if lists:
            if not isinstance(v, list) or not v:
                c.fail(f"[{where}] {k} must be a non-empty list of values, got {v!r}")
            out[k] = [_norm(c, names, k, x, where) for x in v]
        else:
            if isinstance(v, list):  # a match key may list alternatives
                if where.startswith(("exclude", "rule")) and ".set" not in where and v:
                    out[k] = [_norm(c, names, k, x, where) for x in v]
                    continue
                c.fail(f"[{where}] {k} must be a single value, got a list")
            out[k] = _norm(c, names, k, v, where)
    return out


def _read_toml(path: Path) -> dict:
    """The spec file's TOML table; a missing, unreadable or malformed file is one line."""
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError as e:
        raise LpsphError(f"{path}: not a UTF-8 text file (byte {e.object[e.start]:#04x} at "
                         f"offset {e.start}); a spec is TOML text") from None
    except FileNotFoundError:
        raise LpsphError(f"{path}: spec file not found") from None
    except OSError as e:
        raise LpsphError(f"{path}: cannot read spec: {e.strerror or e}") from None
    except tomllib.TOMLDecodeError as e:
        raise LpsphError(f"{path}: invalid TOML: {e}") from None


def _check_header(c: _Checker, raw: dict) -> None:
    """The top-level keys, schema_version, name, description and scene."""
    c.keys(raw, TOP_KEYS, "the spec")
    if "schema_version" not in raw:
        c.fail(f"schema_version is missing; allowed: {SCHEMA_VERSION}")
    if raw["schema_version"] != SCHEMA_VERSION or isinstance(raw["schema_version"], bool):
        c.fail(f"schema_version must be {SCHEMA_VERSION}, got {raw['schema_version']!r}")
    for key in ("name", "scene"):
        if key not in raw:
            c.fail(f"{key} is missing")
    for key in ("name", "description", "scene"):
        if key in raw and not isinstance(raw[key], str):
            c.fail(f"{key} must be a string, got {raw[key]!r}")
    if not _NAME_RE.match(raw["name"]):
        c.fail(f"name must use letters, digits, '_', '-' or '.', got {raw['name']!r}")


def _check_quick_block(c: _Checker, q: dict) -> None:
    """The structural checks of the [quick] block, made for both variants."""
    for k, v in q.items():
        if k in ("scene",) and not isinstance(v, str):
            c.fail(f"quick.scene must be a string, got {v!r}")
        if k == "convergence_at":
            c.times(v, "quick.convergence_at")
        if k in ("runs", "variant"):
            c.tables(v, f"quick.{k}")
        if k == "output":
            c.output(v, "quick.output")


def _apply_quick(c: _Checker, q: dict, parts: dict) -> None:
    """Lay the [quick] block over the spec's parts (scene, conv, runs, variants, output,
    fixed, sweep): a list replaces a sweep axis, a scalar a fixed value."""
    fixed, sweep = parts["fixed"], parts["sweep"]
    for k, v in q.items():
        if k == "scene":
            parts["scene"] = v
        elif k == "convergence_at":
            parts["conv"] = c.times(v, "quick.convergence_at")
        elif k == "runs":
            parts["runs"] = v
        elif k == "variant":
            parts["variants"] = v
        elif k == "output":
            parts["output"].update(c.output(v, "quick.output"))
        elif isinstance(v, list):
            sweep[k] = v
            fixed.pop(k, None)
        else:
            fixed[k] = v
            sweep.pop(k, None)


def _apply_sets(c: _Checker, sets: dict, parts: dict) -> None:
    """--set KEY=VALUE over [fixed] (and out of [sweep]); snapshot_every is an [output] value."""
    for k, v in sets.items():
        if k == "snapshot_every":  # --set snapshot_every=SECONDS: an [output] value
            parts["output"][k] = c.interval(v, "--set snapshot_every")
            continue
        parts["fixed"][k] = v
        parts["sweep"].pop(k, None)


def _parts(c: _Checker, raw: dict, quick: bool, sets: dict | None) -> dict:
    """The spec's tables, structurally checked, with [quick] (if ``quick``) and ``sets``
    laid over them; parameter values are not yet parsed."""
    parts = {"fixed": dict(c.table(raw.get("fixed", {}), "fixed")),
             "sweep": dict(c.table(raw.get("sweep", {}), "sweep")),
             "exclude": c.tables(raw.get("exclude", []), "exclude"),
             "rules": c.tables(raw.get("rule", []), "rule"),
             "runs": c.tables(raw.get("runs", []), "runs"),
             "variants": c.tables(raw.get("variant", [{}]), "variant"),
             "quick": c.table(raw.get("quick", {}), "quick"),
             "scene": raw["scene"],
             "conv": c.times(raw.get("convergence_at", []), "convergence_at"),
             "output": c.output(raw.get("output", {}), "output")}
    for where, block in (("runs", raw), ("quick.runs", parts["quick"])):
        if block.get("runs") == []:
            c.fail(f"{where} is empty: give at least one [[runs]] table, or leave runs out "
                   "for the [sweep] product alone")
    _check_quick_block(c, parts["quick"])
    if quick:
        _apply_quick(c, parts["quick"], parts)
    if sets:
        _apply_sets(c, sets, parts)
    if "frames" in parts["output"] and "snapshot_every" not in parts["output"]:
        c.fail("output.frames needs output.snapshot_every (the frames are particle snapshots)")
    return parts


def _check_rule(c: _Checker, names: dict, r: dict, i: int) -> tuple[dict, dict, dict]:
    """One [[rule]]: (when, set, the dropped parameters at their defaults)."""
    c.keys(r, RULE_KEYS, f"rule[{i}]")
    when = c.table(r.get("when", {}), f"rule[{i}].when")
    if not when:
        c.fail(f"rule[{i}].when is missing or empty")
    st = c.table(r.get("set", {}), f"rule[{i}].set")
    drop = r.get("drop", [])
    if not isinstance(drop, list) or not all(isinstance(x, str) for x in drop):
        c.fail(f"rule[{i}].drop must be a list of parameter names")
    for x in drop:
        if x not in names:
            c.fail(f"unknown parameter {x!r} in rule[{i}].drop; allowed: "
                   f"{', '.join(sorted(names))}")
    return (_check_params(c, names, when, f"rule[{i}].when"),
            _check_params(c, names, st, f"rule[{i}].set"),
            {x: names[x].default for x in drop})


def _check_run_entry(c: _Checker, names: dict, r: dict, i: int) -> tuple[dict, str | None]:
    """One [[runs]] entry: (its parameters, its label or None)."""
    r = dict(r)
    label = r.pop("label", None)
    if label is not None and not isinstance(label, str):
        c.fail(f"runs[{i}].label must be a string, got {label!r}")
    if label is not None and any(ord(ch) < 32 or ord(ch) == 127 for ch in label):
        c.fail(f"runs[{i}].label must not hold a control character (NUL, newline, tab, ...), "
               f"got {label!r}")
    return _check_params(c, names, r, f"runs[{i}]"), label


def _check_excludes(c: _Checker, names: dict, exclude: list) -> list[dict]:
    out = []
    for i, e in enumerate(exclude):
        if not e:
            c.fail(f"exclude[{i}] is empty")
        out.append(_check_params(c, names, e, f"exclude[{i}]"))
    return out


def _scene_names(c: _Checker, scene: str, q: dict) -> dict:
    """The parameter table of ``scene`` (one line if the scene is unknown), with the [quick]
    block's keys checked against it."""
    from lpsph.inputs.scenes import SCENES

    if scene not in SCENES:
        c.fail(f"unknown scene {scene!r}; allowed: {', '.join(SCENES)}")
    names = _param_names(scene)
    for k in q:
        if k not in QUICK_EXTRA and k not in names:
            c.fail(f"unknown parameter {k!r} in quick; allowed: "
                   f"{', '.join(sorted(list(names) + list(QUICK_EXTRA)))}")
    return names


MAX_RUNS = 10_000  # the most runs a spec may count (lpsph sweep --max-runs)


def count_runs(spec: Spec) -> int:
    """The runs a spec counts before it is expanded: the product of its [sweep] axes'
    lengths x its [[runs]] entries (1 without) x its [[variant]] tables (exclusions and
    duplicates not taken off: an upper bound of the expanded runs)."""
    n = math.prod(len(v) for v in spec.sweep.values())
    return n * max(len(spec.runs), 1) * len(spec.variants)


def _check_count(c: _Checker, spec: Spec, max_runs: int) -> None:
    n = count_runs(spec)
    if n > max_runs:
        parts = [f"{len(v)} {k}" for k, v in spec.sweep.items()]
        parts += [f"{len(spec.runs)} [[runs]]"] if spec.runs else []
        parts += [f"{len(spec.variants)} [[variant]]"] if len(spec.variants) > 1 else []
        c.fail(f"the spec counts {n:,} runs ({' x '.join(parts) or 'one run'}), more than "
               f"--max-runs {max_runs}; narrow it, or raise --max-runs")


def load(path: Path | str, quick: bool = False, sets: dict | None = None,
         max_runs: int = MAX_RUNS, expand_runs: bool = True) -> Spec:
    """Read and validate a spec (the quick variant if ``quick``); raise LpsphError. A spec
    that counts more than ``max_runs`` runs (``count_runs``) is refused before it is
    expanded. ``expand_runs``: expand it here too, so a bad combination fails on load."""
    path = Path(path)
    c = _Checker(path)
    raw = _read_toml(path)
    _check_header(c, raw)
    p = _parts(c, raw, quick, sets)
    names = _scene_names(c, p["scene"], p["quick"])
    fixed = _check_params(c, names, p["fixed"], "fixed")
    sweep = _check_params(c, names, p["sweep"], "sweep", lists=True)
    exclude = _check_excludes(c, names, p["exclude"])
    rules = [_check_rule(c, names, r, i) for i, r in enumerate(p["rules"])]
    runs = [_check_run_entry(c, names, r, i) for i, r in enumerate(p["runs"])]
    if not p["variants"]:
        c.fail("variant must hold at least one table (an empty [[variant]]: the runs as they are)")
    variants = [_check_params(c, names, v, f"variant[{i}]") for i, v in enumerate(p["variants"])]
    output = p["output"]
    spec = Spec(path, raw["name"], raw.get("description", ""), p["scene"], fixed, sweep, exclude,
                rules, runs, p["conv"], quick, output.get("snapshot_every"),
                tuple(output.get("frames", ())), variants)
    _check_count(c, spec, max_runs)
    if expand_runs:
        expand(spec)  # resolve every run now, so a bad combination fails on load
    return spec


def _matches(values: dict, cond: dict) -> bool:
    for k, want in cond.items():
        have = values.get(k)
        if isinstance(want, list):
            if have not in want:
                return False
        elif have != want:
            return False
    return True


def _vlabel(label: str | None, var: dict) -> str | None:
    """An entry's label with its variant's values, e.g. 'PCISPH [density=shepard]'."""
    if label is None or not var:
        return label
    return f"{label} [{' '.join(f'{k}={_fmt(v)}' for k, v in var.items())}]"


def _fmt(v) -> str:
    return "auto" if v is None else str(v)


def _combinations(spec: Spec) -> list[tuple[dict, str | None, str | None]]:
    """(values, label, the entry's own label) of every run before exclusions and rules:
    [fixed] x product([sweep]) (under each [[runs]] entry, if any), for each [[variant]]."""
    axes = [dict(zip(spec.sweep, vals, strict=True))
            for vals in itertools.product(*spec.sweep.values())]
    combos = []
    for var in spec.variants:
        if spec.runs:
            for entry, label in spec.runs:
                for ax in axes:
                    combos.append(({**spec.fixed, **ax, **var, **entry}, _vlabel(label, var),
                                   label))
        else:
            for ax in axes:
                combos.append(({**spec.fixed, **ax, **var}, None, None))
    return combos


def _apply_rules(spec: Spec, values: dict, defaults: dict) -> dict | None:
    """``values`` with every matching [[rule]] applied in turn; None if an [[exclude]]
    matches first."""
    full = {**defaults, **values}
    if any(_matches(full, e) for e in spec.exclude):
        return None
    for when, st, drop in spec.rules:
        if _matches(full, when):
            values = {k: v for k, v in values.items() if k not in drop}
            values.update(st)
            full = {**defaults, **values}
    return values


def _resolve(spec: Spec, values: dict) -> RunConfig:
    """The resolved run config; an error names the spec file once."""
    try:
        return resolve(spec.scene, values, where=str(spec.path), foreign="drop")
    except LpsphError as e:
        msg = str(e)
        if not msg.startswith(str(spec.path)):
            msg = f"{spec.path}: {msg}"
        raise LpsphError(msg) from None


def _label_runs(spec: Spec, out: list) -> list[RunSpec]:
    """RunSpecs of the resolved (cfg, run id, label) triples; an unlabelled run is labelled
    by the parameters that vary between the spec's runs (else by the spec's name)."""
    flat = [{**cfg.params, **cfg.scene_params} for cfg, _, _ in out]
    keys = list(dict.fromkeys(k for f in flat for k in f))  # a solver's options: its runs only
    vary = [k for k in keys if len({json.dumps(f.get(k), default=str) for f in flat}) > 1]
    runs = []
    for i, ((cfg, rid, label), f) in enumerate(zip(out, flat, strict=True)):
        varying = {k: f[k] for k in vary if k in f}
        lab = label or (" ".join(f"{k}={_fmt(v)}" for k, v in varying.items()) or spec.name)
        runs.append(RunSpec(spec.name, cfg, rid, lab, spec.convergence_at, spec.quick, varying,
                            spec.snapshot_every, spec.frames, i))
    return runs


def expand(spec: Spec) -> list[RunSpec]:
    """The runs of a spec: [fixed] x product([sweep]) (or each [[runs]] entry), for each
    [[variant]] (its values over [fixed] and [sweep], under the entry's own keys), minus
    exclusions, with the rules applied; duplicates (same run id) are expanded once."""
    c = _Checker(spec.path)
    defaults = {k: p.default for k, p in _param_names(spec.scene).items()}
    out, seen = [], {}
    for values, label, own in _combinations(spec):
        values = _apply_rules(spec, values, defaults)
        if values is None:
            continue
        cfg = _resolve(spec, _paper_values(c, spec.scene, values, defaults))
        rid = run_id(cfg, spec.convergence_at, spec.quick, spec.snapshot_every)
        if rid in seen:  # two [[runs]] labels for one run: one would be lost
            if own is not None and seen[rid] is not None and own != seen[rid]:
                c.fail(f"runs labelled {seen[rid]!r} and {own!r} are the same run (id {rid}): "
                       "one of the labels would be lost; make the runs differ or give one "
                       "label")
            continue
        seen[rid] = own
        out.append((cfg, rid, label))
    if not out:
        c.fail("the spec expands to no runs (check [sweep], [[runs]] and [[exclude]])")
    return _label_runs(spec, out)


def load_runs(path, quick: bool = False, sets: dict | None = None,
              max_runs: int = MAX_RUNS) -> list[RunSpec]:
    return expand(load(path, quick=quick, sets=sets, max_runs=max_runs, expand_runs=False))
