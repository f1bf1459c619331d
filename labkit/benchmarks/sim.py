"""Benchmarks of the sim stage (see labkit.bench)."""
BENCHMARKS = {}
