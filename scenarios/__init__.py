"""Runnable experiments (the paper's and beyond), the ``ctwin`` CLI and benchmarks."""
