"""Benchmarks of the planning stage (see labkit.bench)."""
BENCHMARKS = {}
