"""The output side of experiments, from run files to the paper's tables, figures and report:
tables, claims, readings, figures, frame rendering, VTK export, the report and the published
page. The input side (specs and the sweep runner) is lpsph.sweep.
"""
