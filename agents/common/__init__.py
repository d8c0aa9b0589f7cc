"""What every layer above shares: the policy calling convention, episode rollouts and their
records, where jobs run, the reproducible numerics, and the run directory's format."""
