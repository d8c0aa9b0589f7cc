# TQC hyperparameters (sb3-contrib's Truncated Quantile Critics, Kuznetsov et al. 2020) for
# purl-gym, rl-baselines3-zoo format: the sparse-goal sections of sac.yml with TQC's quantile
# critics (25 quantiles a critic, the top 2 of each critic's dropped from the target).
# `purl-gym train --algo tqc --her` trains with HER as sac.yml does.
# With stock rl_zoo3 (pip install "purl-gym[zoo]"; docs/learners.md, rl-baselines3-zoo):
#   python -m rl_zoo3.train --algo tqc --env PurlReach-v0 --gym-packages purl_gym --conf-file THIS_FILE
#   python -m rl_zoo3.enjoy --algo tqc --env PurlReach-v0 --gym-packages purl_gym --exp-id 1 --no-render
# where THIS_FILE is this installed file: python -c "import importlib.resources as r;
# print(r.files('purl_gym_agents') / 'hyperparams' / 'tqc.yml')". rl_zoo3's --env-kwargs
# replace a section's env_kwargs whole: give all of them (control_type included).

PurlReach-v0:
  policy: 'MultiInputPolicy'
  n_timesteps: !!float 2e5
  buffer_size: 300000
  batch_size: 256
  gamma: 0.98
  learning_rate: !!float 1e-3
  learning_starts: 1000
  tau: 0.05
  top_quantiles_to_drop_per_net: 2
  replay_buffer_class: HerReplayBuffer
  replay_buffer_kwargs: "dict(goal_selection_strategy='future', n_sampled_goal=4)"
  policy_kwargs: "dict(features_extractor_class=importlib.import_module('purl_gym_agents.learning.features').EgocentricGoalExtractor, net_arch=[64, 64], optimizer_kwargs=dict(fused=True))"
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
  top_quantiles_to_drop_per_net: 2
  replay_buffer_class: HerReplayBuffer
  replay_buffer_kwargs: "dict(goal_selection_strategy='future', n_sampled_goal=4, copy_info_dict=True)"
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
  top_quantiles_to_drop_per_net: 2
  replay_buffer_class: HerReplayBuffer
  replay_buffer_kwargs: "dict(goal_selection_strategy='future', n_sampled_goal=4, copy_info_dict=True)"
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
  top_quantiles_to_drop_per_net: 2
  replay_buffer_class: HerReplayBuffer
  replay_buffer_kwargs: "dict(goal_selection_strategy='future', n_sampled_goal=4)"
  policy_kwargs: "dict(features_extractor_class=importlib.import_module('purl_gym_agents.learning.features').EgocentricGoalExtractor, net_arch=[256, 256])"
  env_kwargs: {base_model: kinematic, control_type: twist}
