# PPO hyperparameters for purl-gym, rl-baselines3-zoo format (one section per env id).
# Versioned with the package; `purl-gym train` records the exact values used in config.yml.
# EgocentricGoalExtractor is purl_gym_agents.features.EgocentricGoalExtractor (the goal in the
# platform frame); rl-baselines3-zoo evaluates these strings in its own namespace, so
# there the name must be imported first, or the entry dropped.
# PPO is meant for the Dense twins (no HER).

PurlReachDense-v0:
  policy: 'MultiInputPolicy'
  n_timesteps: !!float 200000.0
  n_envs: 4
  n_steps: 512
  batch_size: 256
  n_epochs: 10
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(features_extractor_class=EgocentricGoalExtractor, net_arch=dict(pi=[256, 256], vf=[256, 256]))"
  env_kwargs: {base_model: kinematic, control_type: twist}

PurlCarryDense-v0:
  policy: 'MultiInputPolicy'
  n_timesteps: !!float 800000.0
  n_envs: 4
  n_steps: 512
  batch_size: 256
  n_epochs: 10
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(features_extractor_class=EgocentricGoalExtractor, net_arch=dict(pi=[256, 256], vf=[256, 256]))"
  env_kwargs: {base_model: kinematic, control_type: twist}

PurlPickAndPlaceDense-v0:
  policy: 'MultiInputPolicy'
  n_timesteps: !!float 1200000.0
  n_envs: 4
  n_steps: 512
  batch_size: 256
  n_epochs: 10
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(features_extractor_class=EgocentricGoalExtractor, net_arch=dict(pi=[256, 256], vf=[256, 256]))"
  env_kwargs: {base_model: kinematic, control_type: twist}

PurlNavigateDense-v0:
  policy: 'MultiInputPolicy'
  n_timesteps: !!float 200000.0
  n_envs: 4
  n_steps: 512
  batch_size: 256
  n_epochs: 10
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(features_extractor_class=EgocentricGoalExtractor, net_arch=dict(pi=[256, 256], vf=[256, 256]))"
  env_kwargs: {base_model: kinematic, control_type: twist}
