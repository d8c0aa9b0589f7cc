# DDPG hyperparameters for purl-gym, rl-baselines3-zoo format (one section per env id).
# Versioned with the package; `purl-gym train` records the exact values used in config.yml.
# The features extractor is named as importlib.import_module('purl_gym_agents.learning.features')
# .EgocentricGoalExtractor (the goal in the platform frame): rl-baselines3-zoo evaluates the
# string as it stands, and purl-gym train reads it without eval, allowing only literals and
# that class. With stock rl_zoo3 (pip install "purl-gym[zoo]"; docs/learners.md, rl-baselines3-zoo):
#   python -m rl_zoo3.train --algo ddpg --env PurlReach-v0 --gym-packages purl_gym --conf-file THIS_FILE
#   python -m rl_zoo3.enjoy --algo ddpg --env PurlReach-v0 --gym-packages purl_gym --exp-id 1 --no-render
# where THIS_FILE is this installed file: python -c "import importlib.resources as r;
# print(r.files('purl_gym_agents') / 'hyperparams' / 'ddpg.yml')". rl_zoo3's --env-kwargs
# replace a section's env_kwargs whole: give all of them (control_type included).

PurlReach-v0:
  policy: 'MultiInputPolicy'
  n_timesteps: !!float 5e4
  buffer_size: 300000
  batch_size: 256
  gamma: 0.95
  learning_rate: !!float 1e-3
  learning_starts: 1000
  tau: 0.05
  replay_buffer_class: HerReplayBuffer
  replay_buffer_kwargs: "dict(goal_selection_strategy='future', n_sampled_goal=4)"
  policy_kwargs: "dict(features_extractor_class=importlib.import_module('purl_gym_agents.learning.features').EgocentricGoalExtractor, net_arch=[256, 256])"
  env_kwargs: {base_model: kinematic, control_type: twist}

PurlReachDense-v0:
  policy: 'MultiInputPolicy'
  n_timesteps: !!float 5e4
  buffer_size: 300000
  batch_size: 256
  gamma: 0.95
  learning_rate: !!float 1e-3
  learning_starts: 1000
  tau: 0.05
  policy_kwargs: "dict(features_extractor_class=importlib.import_module('purl_gym_agents.learning.features').EgocentricGoalExtractor, net_arch=[256, 256])"
  env_kwargs: {base_model: kinematic, control_type: twist}

PurlCarry-v0:
  policy: 'MultiInputPolicy'
  n_timesteps: !!float 2e5
  buffer_size: 300000
  batch_size: 256
  gamma: 0.95
  learning_rate: !!float 1e-3
  learning_starts: 1000
  tau: 0.05
  replay_buffer_class: HerReplayBuffer
  replay_buffer_kwargs: "dict(goal_selection_strategy='future', n_sampled_goal=4, copy_info_dict=True)"
  policy_kwargs: "dict(features_extractor_class=importlib.import_module('purl_gym_agents.learning.features').EgocentricGoalExtractor, net_arch=[256, 256])"
  env_kwargs: {base_model: kinematic, control_type: twist}

PurlCarryDense-v0:
  policy: 'MultiInputPolicy'
  n_timesteps: !!float 2e5
  buffer_size: 300000
  batch_size: 256
  gamma: 0.95
  learning_rate: !!float 1e-3
  learning_starts: 1000
  tau: 0.05
  policy_kwargs: "dict(features_extractor_class=importlib.import_module('purl_gym_agents.learning.features').EgocentricGoalExtractor, net_arch=[256, 256])"
  env_kwargs: {base_model: kinematic, control_type: twist}

PurlPickAndPlace-v0:
  policy: 'MultiInputPolicy'
  n_timesteps: !!float 3e5
  buffer_size: 300000
  batch_size: 256
  gamma: 0.95
  learning_rate: !!float 1e-3
  learning_starts: 1000
  tau: 0.05
  replay_buffer_class: HerReplayBuffer
  replay_buffer_kwargs: "dict(goal_selection_strategy='future', n_sampled_goal=4, copy_info_dict=True)"
  policy_kwargs: "dict(features_extractor_class=importlib.import_module('purl_gym_agents.learning.features').EgocentricGoalExtractor, net_arch=[256, 256])"
  env_kwargs: {base_model: kinematic, control_type: twist}

PurlPickAndPlaceDense-v0:
  policy: 'MultiInputPolicy'
  n_timesteps: !!float 3e5
  buffer_size: 300000
  batch_size: 256
  gamma: 0.95
  learning_rate: !!float 1e-3
  learning_starts: 1000
  tau: 0.05
  policy_kwargs: "dict(features_extractor_class=importlib.import_module('purl_gym_agents.learning.features').EgocentricGoalExtractor, net_arch=[256, 256])"
  env_kwargs: {base_model: kinematic, control_type: twist}

PurlNavigate-v0:
  policy: 'MultiInputPolicy'
  n_timesteps: !!float 5e4
  buffer_size: 300000
  batch_size: 256
  gamma: 0.95
  learning_rate: !!float 1e-3
  learning_starts: 1000
  tau: 0.05
  replay_buffer_class: HerReplayBuffer
  replay_buffer_kwargs: "dict(goal_selection_strategy='future', n_sampled_goal=4)"
  policy_kwargs: "dict(features_extractor_class=importlib.import_module('purl_gym_agents.learning.features').EgocentricGoalExtractor, net_arch=[256, 256])"
  env_kwargs: {base_model: kinematic, control_type: twist}

PurlNavigateDense-v0:
  policy: 'MultiInputPolicy'
  n_timesteps: !!float 5e4
  buffer_size: 300000
  batch_size: 256
  gamma: 0.95
  learning_rate: !!float 1e-3
  learning_starts: 1000
  tau: 0.05
  policy_kwargs: "dict(features_extractor_class=importlib.import_module('purl_gym_agents.learning.features').EgocentricGoalExtractor, net_arch=[256, 256])"
  env_kwargs: {base_model: kinematic, control_type: twist}
