"""Benchmarks that print JSON: twin, estimators, sweep, recording (``ctwin bench TARGET``)."""
