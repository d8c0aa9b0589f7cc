"""Policies from spec strings (``planner``, ``sac:PATH``, ``pretrained:ID``, ...) and the
models shipped with the package."""
