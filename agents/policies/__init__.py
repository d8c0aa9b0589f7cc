"""The built-in policies behind stable-baselines3's ``predict``: the paper's planner as a
policy for every task (:mod:`~purl_gym_agents.policies.planner`) and uniform random actions."""
