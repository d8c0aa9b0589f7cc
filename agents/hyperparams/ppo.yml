# PPO hyperparameters for purl-gym, rl-baselines3-zoo format (one section per env id).
# Versioned with the package; `purl-gym train` records the exact values used in config.yml.
# The features extractor is named as importlib.import_module('purl_gym_agents.learning.features')
# .EgocentricGoalExtractor (the goal in the platform frame): rl-baselines3-zoo evaluates the
# string as it stands, and purl-gym train reads it without eval, allowing only literals and
# that class. With stock rl_zoo3 (pip install "purl-gym[zoo]"; docs/learners.md, rl-baselines3-zoo):
#   python -m rl_zoo3.train --algo ppo --env PurlReachDense-v0 --gym-packages purl_gym --conf-file THIS_FILE
#   python -m rl_zoo3.enjoy --algo ppo --env PurlReachDense-v0 --gym-packages purl_gym --exp-id 1 --no-render
# where THIS_FILE is this installed file: python -c "import importlib.resources as r;
# print(r.files('purl_gym_agents') / 'hyperparams' / 'ppo.yml')". rl_zoo3's --env-kwargs
# replace a section's env_kwargs whole: give all of them (control_type included).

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
  policy_kwargs: "dict(features_extractor_class=importlib.import_module('purl_gym_agents.learning.features').EgocentricGoalExtractor, net_arch=dict(pi=[256, 256], vf=[256, 256]))"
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
  policy_kwargs: "dict(features_extractor_class=importlib.import_module('purl_gym_agents.learning.features').EgocentricGoalExtractor, net_arch=dict(pi=[256, 256], vf=[256, 256]))"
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
  policy_kwargs: "dict(features_extractor_class=importlib.import_module('purl_gym_agents.learning.features').EgocentricGoalExtractor, net_arch=dict(pi=[256, 256], vf=[256, 256]))"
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
  policy_kwargs: "dict(features_extractor_class=importlib.import_module('purl_gym_agents.learning.features').EgocentricGoalExtractor, net_arch=dict(pi=[256, 256], vf=[256, 256]))"
  env_kwargs: {base_model: kinematic, control_type: twist}
