"""Benchmarks of the grading stage (see labkit.bench)."""
BENCHMARKS = {}
