# Behaviour cloning + DAgger from a planner policy (purl-gym train --algo bc), one section per
# env id. Not an rl-baselines3-zoo algorithm: the keys are purl_gym_agents.learning.dagger.IMITATION_KEYS.
# The learner is an SB3 SAC actor (policy_kwargs as in sac.yml) fitted to the `expert`'s
# actions (planner: the staged scheme; feedback-planner: closed on the observation, every
# task) with the `loss` (mse, l1, huber): round 0 on `demonstrations` expert episodes, then
# `dagger_rounds` rounds of `dagger_episodes` learner episodes labelled by the expert, `epochs`
# passes after each. Optional keys (docs/learners.md): near_goal_weight, dagger_beta, rate_twins,
# history, chunk, ensemble_decay, finetune_steps, finetune_algo, finetune_warmup, finetune_std, finetune_demos.

PurlReach-v0:
  expert: planner
  demonstrations: 20
  dagger_rounds: 4
  dagger_episodes: 10
  epochs: 20
  batch_size: 256
  learning_rate: !!float 1e-3
  policy_kwargs: "dict(features_extractor_class=importlib.import_module('purl_gym_agents.learning.features').StandardisedEgocentricExtractor, net_arch=[256, 256])"
  env_kwargs: {base_model: kinematic, control_type: twist}

PurlNavigate-v0:
  expert: feedback-planner
  loss: l1
  demonstrations: 50
  dagger_rounds: 8
  dagger_episodes: 20
  epochs: 10
  batch_size: 256
  learning_rate: !!float 1e-3
  policy_kwargs: "dict(features_extractor_class=importlib.import_module('purl_gym_agents.learning.features').RobotFrameExtractor, net_arch=[256, 256])"
  env_kwargs: {base_model: kinematic, control_type: twist}

PurlCarry-v0:
  expert: planner
  demonstrations: 60
  dagger_rounds: 6
  dagger_episodes: 15
  epochs: 20
  batch_size: 256
  learning_rate: !!float 1e-3
  policy_kwargs: "dict(features_extractor_class=importlib.import_module('purl_gym_agents.learning.features').StandardisedEgocentricExtractor, net_arch=[256, 256])"
  env_kwargs: {base_model: kinematic, control_type: twist}

PurlPickAndPlace-v0:
  expert: planner
  demonstrations: 60
  dagger_rounds: 6
  dagger_episodes: 15
  epochs: 20
  batch_size: 256
  learning_rate: !!float 1e-3
  policy_kwargs: "dict(features_extractor_class=importlib.import_module('purl_gym_agents.learning.features').StandardisedEgocentricExtractor, net_arch=[256, 256])"
  env_kwargs: {base_model: kinematic, control_type: twist}
