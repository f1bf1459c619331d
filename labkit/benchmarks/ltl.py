"""Benchmarks of the ltl stage (see labkit.bench)."""
BENCHMARKS = {}
