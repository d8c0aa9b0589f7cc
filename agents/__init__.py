"""Baseline policies (the PURL-II paper's planner and controllers) and learners for purl-gym."""
