"""Tasks: goals, success evaluation and observations of the task-specific objects."""
