"""Benchmarks of every stage, one module per stage; see :mod:`labkit.bench`."""
