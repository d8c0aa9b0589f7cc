"""Policies from spec strings (``planner``, ``sac:PATH``, ``pretrained:ID``,
``planner-residual:ID``, ...) and the models shipped with the package."""
