"""Benchmark workloads behind ``mplog bench``: generated inputs and the measurements made on them."""
