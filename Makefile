# lpsph front door. Nothing here prompts.
PY ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: venv test test-slow lint quick paper table1 table2 tables figures report demo bench clean clean-results

$(STAMP): pyproject.toml
	@command -v $(PY) >/dev/null 2>&1 || { echo "Error: $(PY) not found (set PY=...)"; exit 2; }
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test]"
	touch $(STAMP)

venv: $(STAMP)

test: $(STAMP)
	$(BIN)/python -m pytest -q

test-slow: $(STAMP)
	$(BIN)/python -m pytest -q -m slow

lint: $(STAMP)
	$(BIN)/python -m ruff check .

# the experiment pipeline (experiments/*.toml -> results/); sweeps are resumable: finished
# runs (complete or diverged) are skipped
JOBS ?= 2
RESULTS ?= results
QUICK_SPECS := table1 table2 fig5 fig6 fig2 fig3 fig7 fig8 fig9
PAPER_SPECS := table1 table2 table2_3d fig5 fig6 fig2 fig3 fig7 fig8 fig9
FIGS := fig2 fig3 fig4 fig5 fig6 fig7 fig8 fig9
LPSPH := $(BIN)/lpsph

# the quick reproduction: short, coarse variants ([quick] blocks), about 10 minutes on 2 cores
quick: $(STAMP)
	for s in $(QUICK_SPECS); do $(LPSPH) sweep experiments/$$s.toml --quick --jobs $(JOBS) --results $(RESULTS) || exit 1; done
	$(LPSPH) table table1 --results $(RESULTS)
	$(LPSPH) table table2 --results $(RESULTS)
	for f in $(FIGS); do $(LPSPH) figure $$f --results $(RESULTS) || exit 1; done
	$(LPSPH) report --results $(RESULTS)

# the full specs (hours to days; rerun to resume)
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

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_core.py

clean-results:
	rm -rf runs results/runs results/tables results/figures results/bench results/REPORT.md

clean: clean-results
	rm -rf $(VENV) .pytest_cache .ruff_cache
	find . -name __pycache__ -prune -exec rm -rf {} +
