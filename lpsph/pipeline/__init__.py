"""From experiment specs to the paper's tables, figures and report: the spec format, the sweep
runner, tables, figures, frame rendering, VTK export and the report.
"""
