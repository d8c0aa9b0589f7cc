# Residual SAC on the paper's planner (purl-gym train --algo residual), rl-baselines3-zoo format
# plus one key, residual_scale: the learner sets a gain in [1 - residual_scale, 1 + residual_scale]
# on each of the planner policy's motion commands (purl_gym_agents.learning.residual). SAC without
# HER (the planner's action, part of the learner's observation, depends on the desired goal);
# the actor's mean layer starts at zero (every gain 1), so the untrained learner acts as the planner;
# residual_penalty weighs the action cost mean(r^2) paid each step (a gain leaves 1 only where it
# pays; without it the gains drifted where the sparse reward says nothing).
# PlannerActionExtractor: the egocentric goal features plus the planner's action.
# 5000 steps on every task: Carry and PickAndPlace were best at 2500-5000 steps and fell by
# 10 000 (10-episode evaluations 100/100/80/70 % and 90/80/10/0 %, seed 0, docs/learners.md).

PurlReach-v0:
  policy: 'MultiInputPolicy'
  n_timesteps: !!float 5e3
  residual_scale: 0.5
  residual_penalty: 4.0
  buffer_size: 300000
  batch_size: 256
  gamma: 0.99
  learning_rate: !!float 3e-4
  learning_starts: 1000
  tau: 0.005
  policy_kwargs: "dict(features_extractor_class=importlib.import_module('purl_gym_agents.learning.features').PlannerActionExtractor, net_arch=[64, 64], optimizer_kwargs=dict(fused=True))"
  env_kwargs: {base_model: kinematic, control_type: twist}

PurlNavigate-v0:
  policy: 'MultiInputPolicy'
  n_timesteps: !!float 5e3
  residual_scale: 0.5
  residual_penalty: 4.0
  buffer_size: 300000
  batch_size: 256
  gamma: 0.99
  learning_rate: !!float 3e-4
  learning_starts: 1000
  tau: 0.005
  policy_kwargs: "dict(features_extractor_class=importlib.import_module('purl_gym_agents.learning.features').PlannerActionExtractor, net_arch=[64, 64], optimizer_kwargs=dict(fused=True))"
  env_kwargs: {base_model: kinematic, control_type: twist}

PurlCarry-v0:
  policy: 'MultiInputPolicy'
  n_timesteps: !!float 5e3
  residual_scale: 0.5
  residual_penalty: 4.0
  buffer_size: 300000
  batch_size: 256
  gamma: 0.99
  learning_rate: !!float 3e-4
  learning_starts: 1000
  tau: 0.005
  policy_kwargs: "dict(features_extractor_class=importlib.import_module('purl_gym_agents.learning.features').PlannerActionExtractor, net_arch=[64, 64], optimizer_kwargs=dict(fused=True))"
  env_kwargs: {base_model: kinematic, control_type: twist}

PurlPickAndPlace-v0:
  policy: 'MultiInputPolicy'
  n_timesteps: !!float 5e3
  residual_scale: 0.5
  residual_penalty: 4.0
  buffer_size: 300000
  batch_size: 256
  gamma: 0.99
  learning_rate: !!float 3e-4
  learning_starts: 1000
  tau: 0.005
  policy_kwargs: "dict(features_extractor_class=importlib.import_module('purl_gym_agents.learning.features').PlannerActionExtractor, net_arch=[64, 64], optimizer_kwargs=dict(fused=True))"
  env_kwargs: {base_model: kinematic, control_type: twist}
