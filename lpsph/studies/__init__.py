"""Studies beside the reproduction: per-step benchmarks, physical validation, stress tests."""
