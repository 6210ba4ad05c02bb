# lpsph front door. Nothing here prompts.
PY ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: venv test test-slow lint validate quick readings readings-quick paper publish table1 table2 tables figures report demo bench bench-docs bench-peers bench-peers-verify bench-scaling bench-ab bench-floors bench-cost bench-stress bench-compare bench-solution bench-test pareto pareto-quick clean clean-results

$(STAMP): pyproject.toml
	@command -v $(PY) >/dev/null 2>&1 || { echo "Error: $(PY) not found (set PY=...)"; exit 2; }
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test]"
	touch $(STAMP)

venv: $(STAMP)

# two pytest workers (pytest-xdist): the tests are independent, each worker compiles or
# loads what its tests use; TEST_WORKERS=0 runs them in one process
TEST_WORKERS ?= 2
test: $(STAMP)
	$(BIN)/python -m pytest -q -n $(TEST_WORKERS)

test-slow: $(STAMP)
	$(BIN)/python -m pytest -q -m slow

lint: $(STAMP)
	$(BIN)/python -m ruff check .

# the experiment pipeline (experiments/*.toml -> results/); sweeps are resumable: finished
# runs (complete or diverged) are skipped, interrupted ones resume from their checkpoints
JOBS ?= 2
RESULTS ?= results
QUICK_SPECS := table1 table2 fig5 fig5_2d fig6 fig2 fig3 fig7 fig8 fig9
PAPER_SPECS := table1 table2 table2_3d fig5 fig5_2d fig6 fig2 fig3 fig7 fig8 fig9
FIGS := fig2 fig3 fig4 fig5 fig5_2d fig6 fig7 fig8 fig9
LPSPH := $(BIN)/lpsph

# the quick reproduction: short, coarse variants ([quick] blocks), about 10 minutes on 2 cores, plus
# about 7 for the readings study (readings-quick)
quick: $(STAMP)
	for s in $(QUICK_SPECS); do $(LPSPH) sweep experiments/$$s.toml --quick --jobs $(JOBS) --results $(RESULTS) || exit 1; done
	$(LPSPH) table table1 --results $(RESULTS)
	$(LPSPH) table table2 --results $(RESULTS)
	for f in $(FIGS); do $(LPSPH) figure $$f --results $(RESULTS) || exit 1; done
	$(MAKE) readings-quick
	$(LPSPH) report --results $(RESULTS)

# which reading of the paper's open choices reproduces which claim (experiments/readings.toml)
# (2D dam break and the reduced 3D water drop; quick: about 7 minutes on 2 cores)
readings-quick: $(STAMP)
	$(LPSPH) sweep experiments/readings.toml --quick --jobs $(JOBS) --results $(RESULTS)
	$(LPSPH) sweep experiments/readings_3d.toml --quick --jobs $(JOBS) --results $(RESULTS)
	$(LPSPH) sweep experiments/readings_protocols.toml --quick --jobs $(JOBS) --results $(RESULTS)
	$(LPSPH) table readings --results $(RESULTS)
	$(LPSPH) figure readings --results $(RESULTS)

readings: $(STAMP)
	$(LPSPH) sweep experiments/readings.toml --jobs $(JOBS) --results $(RESULTS)
	$(LPSPH) sweep experiments/readings_3d.toml --jobs $(JOBS) --results $(RESULTS)
	$(LPSPH) sweep experiments/readings_protocols.toml --jobs $(JOBS) --results $(RESULTS)
	$(LPSPH) table readings --results $(RESULTS)
	$(LPSPH) figure readings --results $(RESULTS)

# the full specs (hours on 2 cores, docs/paper-cost.md); rerun to resume: finished runs are
# skipped, an interrupted one continues from its checkpoint
paper: $(STAMP)
	for s in $(PAPER_SPECS); do $(LPSPH) sweep experiments/$$s.toml --jobs $(JOBS) --results $(RESULTS) || exit 1; done
	$(MAKE) tables figures report

table1: $(STAMP)
	$(LPSPH) sweep experiments/table1.toml --jobs $(JOBS) --results $(RESULTS)
	$(LPSPH) table table1 --results $(RESULTS)

table2: $(STAMP)
	$(LPSPH) sweep experiments/table2.toml --jobs $(JOBS) --results $(RESULTS)
	$(LPSPH) table table2 --results $(RESULTS)

tables: $(STAMP)
	$(LPSPH) table table1 --results $(RESULTS)
	$(LPSPH) table table2 --results $(RESULTS)

figures: $(STAMP)
	for f in $(FIGS); do $(LPSPH) figure $$f --results $(RESULTS) || exit 1; done

report: $(STAMP)
	$(LPSPH) report --results $(RESULTS)

# the published reproduction: $(DIR)/README.md with its CSVs and figures from $(RESULTS) (only
# read), and the claims block of README.md (docs/publish.md); commit the page only from the
# full-size runs (make paper, make readings, make validate, make pareto)
DIR ?= docs/reproduction
publish: $(STAMP)
	$(LPSPH) publish $(RESULTS) $(DIR) --readme README.md

# physical validation: hydrostatics, dam-break surge front vs Koshizuka & Oka 1996, resolution
# study (results/validation/); VALIDATE_FLAGS=--quick for the seconds-long smoke variant
VALIDATE_FLAGS ?=
validate: $(STAMP)
	$(LPSPH) validate --results $(RESULTS) --study resolution $(VALIDATE_FLAGS)

# performance: the standard benchmark set -> results/bench/standard_{2d,3d}.{csv,md,jsonl}, and
# records with the commit, machine and versions in $(RECORDS) (commit them), rendered into
# docs/bench-records.md by bench-docs
BENCH_STEPS ?= 200
RECORDS ?= benchmarks/records
bench: $(STAMP)
	$(LPSPH) bench dam_break_2d --solver all --threads 1 --threads 2 --steps $(BENCH_STEPS) --results $(RESULTS) --tag standard_2d --record $(RECORDS)
	$(LPSPH) bench dam_break_3d --solver all --threads 1 --threads 2 --steps 10 --results $(RESULTS) --tag standard_3d --record $(RECORDS)

# the docs' measured tables from the committed records (nothing is measured; tests/test_docs.py
# checks the same): docs/bench-records.md, the record tables of docs/floors.md and
# docs/benchmarks.md, and the pages of the finished experiments (benchmarks/experiments/)
bench-docs: $(STAMP)
	$(LPSPH) bench-records $(sort $(wildcard $(RECORDS)/bench-*.jsonl)) --out docs/bench-records.md
	$(BIN)/python benchmarks/doc_tables.py docs/floors.md docs/benchmarks.md docs/peers-verification.md docs/time-to-solution.md
	$(BIN)/python benchmarks/experiments/robustness/robustness.py page
	$(BIN)/python benchmarks/experiments/iisph_dfsph_options/iisph_dfsph_options.py page
	$(BIN)/python benchmarks/experiments/periodic_cost/periodic_cost.py page

# cost and memory against particle count, dam_break_3d at about 33k..1M fluid particles
SCALING_RES := --resolution 0.668 --resolution 0.874 --resolution 1.0066 --resolution 1.312 --resolution 1.654 --resolution 2.083
bench-scaling: $(STAMP)
	$(LPSPH) bench dam_break_3d --solver all $(SCALING_RES) --set neighbor_skin=0 --threads 1 --threads 2 --steps 5 --warmup 1 --results $(RESULTS) --tag scaling
	$(LPSPH) figure scaling --results $(RESULTS)

# run time against density error (dt x eta per solver), 2D dam break and reduced 3D drop
pareto: $(STAMP)
	$(LPSPH) sweep experiments/pareto.toml --jobs 1 --results $(RESULTS)
	$(LPSPH) sweep experiments/pareto_3d.toml --jobs 1 --results $(RESULTS)
	$(LPSPH) figure pareto --results $(RESULTS)

pareto-quick: $(STAMP)
	$(LPSPH) sweep experiments/pareto.toml --quick --jobs 1 --results $(RESULTS)
	$(LPSPH) sweep experiments/pareto_3d.toml --quick --jobs 1 --results $(RESULTS)
	$(LPSPH) figure pareto --results $(RESULTS)

# ours next to PySPH (2D) and SPlisHSPlasH (3D); the peers get their own environment,
# benchmarks/peers/.venv (never a dependency of lpsph); about 10-15 minutes on 2 cores.
# PEERS_ARGS="--quick" for a smoke test, e.g. "--threads 1 --steps 10"
PEERS_ARGS ?=
bench-peers: $(STAMP)
	$(BIN)/python benchmarks/peers/run_peers.py --record $(RECORDS) $(PEERS_ARGS)

# the verification cases beside PySPH's own examples (elliptical drop, Taylor-Green vortex), 1
# thread; a record in $(RECORDS)/peers-verification-DATE-COMMIT.csv (docs/peers-verification.md)
bench-peers-verify: $(STAMP)
	$(BIN)/python benchmarks/peers/run_peers.py --cases drop,tg --threads 1 --record $(RECORDS) $(PEERS_VERIFY_ARGS)

# time to solution: dam_break_3d (110,592 fluid particles) to 1 s by ours and SPlisHSPlasH, each
# at its own adaptive step, ours' eta matched to SPlisHSPlasH's measured mean error, 1 and 2
# threads; a record in $(RECORDS)/time_to_solution-DATE-COMMIT.csv (docs/time-to-solution.md).
# The peers' environment first (pysplishsplash only). SOLUTION_ARGS="--quick" for a smoke test
SOLUTION_ARGS ?= --match-error
bench-solution: $(STAMP)
	$(BIN)/python benchmarks/peers/run_peers.py --cases 3d --install-only
	$(LPSPH) bench --to-solution --threads 1 --threads 2 --results $(RESULTS) --record $(RECORDS) $(SOLUTION_ARGS)

# two trees' per-step cost side by side (benchmarks/bench_ab.py: run it from each tree in turn,
# AB_PY a Python without lpsph installed and PYTHONPATH=TREE; docs/floors.md), e.g.
# AB_ARGS="--label main --threads 1 --threads 2"; the rows go to stdout (append them to a record)
AB_PY ?= $(BIN)/python
AB_ARGS ?= --label main
bench-ab: $(STAMP)
	$(AB_PY) benchmarks/bench_ab.py $(AB_ARGS)

# this machine's floors for the passes over the neighbour lists and each solver beside them
# (benchmarks/floor_probe.py, docs/floors.md), e.g. FLOOR_ARGS="--threads 1 --solver dfsph --record FILE"
FLOOR_ARGS ?= --threads 1 --threads 2
bench-floors: $(STAMP)
	$(BIN)/python benchmarks/floor_probe.py $(FLOOR_ARGS)

# the paper's cost from the runs in $(RESULTS): one row per run of make paper's specs -> a record
# in benchmarks/records/ (benchmarks/paper_cost.py summary; render it with its `render` subcommand)
COST_ARGS ?=
bench-cost: $(STAMP)
	$(BIN)/python benchmarks/paper_cost.py summary --results $(RESULTS) $(COST_ARGS)

# the stress cases of lpsph.studies.stress for every solver as one table; STRESS_ARGS=--fast
# skips the physics runs (the full table takes a few minutes on 2 cores)
STRESS_ARGS ?=
bench-stress: $(STAMP)
	$(BIN)/python benchmarks/stress_table.py $(STRESS_ARGS)

# two results folders' run files compared run by run (bit-identical after a change?):
# make bench-compare A=results_before B=results_after
A ?= results_a
B ?= results_b
bench-compare: $(STAMP)
	$(BIN)/python benchmarks/compare_runs.py $(A) $(B)

# the tests that load the benchmark scripts and the harness (marked bench, not in make test)
bench-test: $(STAMP)
	$(BIN)/python -m pytest -q -m bench

clean-results:
	rm -rf runs results/runs results/tables results/figures results/bench results/validation results/REPORT.md

clean: clean-results
	rm -rf $(VENV) .pytest_cache .ruff_cache
	find . -name __pycache__ -prune -exec rm -rf {} +
