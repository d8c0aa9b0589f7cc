"""Experiments over policies: the benchmark, dataset collection, the results file and
learning curves."""
