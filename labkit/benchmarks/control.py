"""Benchmarks of the control stage (see labkit.bench)."""
BENCHMARKS = {}
