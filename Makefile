# lpsph front door. Nothing here prompts.
PY ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: venv test test-slow lint quick demo bench clean clean-results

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

# the quick reproduction (until the pipeline lands: the 2D dam break with each solver)
quick: $(STAMP)
	$(BIN)/lpsph run dam_break_2d --solver wcsph  --t-end 1.0 --out runs/dam_break_2d_wcsph.nc --overwrite
	$(BIN)/lpsph run dam_break_2d --solver pcisph --dt 1e-3 --t-end 1.0 --out runs/dam_break_2d_pcisph.nc --overwrite || true
	$(BIN)/lpsph run dam_break_2d --solver ilpsph --lmax 0 --dt 1e-3 --t-end 1.0 --out runs/dam_break_2d_ilpsph.nc --overwrite || true

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_core.py

clean-results:
	rm -rf runs results/runs results/tables results/figures results/bench results/REPORT.md

clean: clean-results
	rm -rf $(VENV) .pytest_cache .ruff_cache
	find . -name __pycache__ -prune -exec rm -rf {} +
