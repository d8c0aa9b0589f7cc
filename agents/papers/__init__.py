"""The papers' numerical results redone: the scenarios and experiments, the figures, and the
experiment demo."""
