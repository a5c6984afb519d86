"""Runnable benchmark suites; results go to benchmarks/RESULTS.md."""
