# Residual SAC on the paper's planner (purl-gym train --algo residual), rl-baselines3-zoo format
# plus one key, residual_scale: the learner sets a gain in [1 - residual_scale, 1 + residual_scale]
# on each of the planner policy's motion commands (purl_gym_agents.residual). SAC without
# HER (the planner's action, part of the learner's observation, depends on the desired goal);
# the actor's mean layer starts at zero (every gain 1), so the untrained learner acts as the planner.
# PlannerActionExtractor: the egocentric goal features plus the planner's action.

PurlReach-v0:
  policy: 'MultiInputPolicy'
  n_timesteps: !!float 2e4
  residual_scale: 0.5
  buffer_size: 300000
  batch_size: 256
  gamma: 0.98
  learning_rate: !!float 3e-4
  learning_starts: 1000
  tau: 0.005
  policy_kwargs: "dict(features_extractor_class=importlib.import_module('purl_gym_agents.features').PlannerActionExtractor, net_arch=[64, 64], optimizer_kwargs=dict(fused=True))"
  env_kwargs: {base_model: kinematic, control_type: twist}

PurlNavigate-v0:
  policy: 'MultiInputPolicy'
  n_timesteps: !!float 2e4
  residual_scale: 0.5
  buffer_size: 300000
  batch_size: 256
  gamma: 0.98
  learning_rate: !!float 3e-4
  learning_starts: 1000
  tau: 0.005
  policy_kwargs: "dict(features_extractor_class=importlib.import_module('purl_gym_agents.features').PlannerActionExtractor, net_arch=[64, 64], optimizer_kwargs=dict(fused=True))"
  env_kwargs: {base_model: kinematic, control_type: twist}

PurlCarry-v0:
  policy: 'MultiInputPolicy'
  n_timesteps: !!float 3e4
  residual_scale: 0.5
  buffer_size: 300000
  batch_size: 256
  gamma: 0.98
  learning_rate: !!float 3e-4
  learning_starts: 1000
  tau: 0.005
  policy_kwargs: "dict(features_extractor_class=importlib.import_module('purl_gym_agents.features').PlannerActionExtractor, net_arch=[64, 64], optimizer_kwargs=dict(fused=True))"
  env_kwargs: {base_model: kinematic, control_type: twist}

PurlPickAndPlace-v0:
  policy: 'MultiInputPolicy'
  n_timesteps: !!float 3e4
  residual_scale: 0.5
  buffer_size: 300000
  batch_size: 256
  gamma: 0.98
  learning_rate: !!float 3e-4
  learning_starts: 1000
  tau: 0.005
  policy_kwargs: "dict(features_extractor_class=importlib.import_module('purl_gym_agents.features').PlannerActionExtractor, net_arch=[64, 64], optimizer_kwargs=dict(fused=True))"
  env_kwargs: {base_model: kinematic, control_type: twist}
