"""The input side of experiments: a TOML spec validated and expanded into runs (spec), and
the sweep that runs them into results/runs/<experiment>/ (runner, with its local and dask
executors). The output side, from run files to tables, figures and the page, is
lpsph.pipeline.
"""
