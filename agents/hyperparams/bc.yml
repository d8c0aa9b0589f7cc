# Behaviour cloning + DAgger from the planner policy (purl-gym train --algo bc), one section per
# env id. Not an rl-baselines3-zoo algorithm: the keys are purl_gym_agents.learning.dagger.IMITATION_KEYS.
# The learner is an SB3 SAC actor (policy_kwargs as in sac.yml) fitted by least squares to the
# planner's actions: round 0 on `demonstrations` planner episodes, then `dagger_rounds` rounds
# of `dagger_episodes` learner episodes labelled by the planner, `epochs` passes after each.

PurlReach-v0:
  demonstrations: 20
  dagger_rounds: 4
  dagger_episodes: 10
  epochs: 20
  batch_size: 256
  learning_rate: !!float 1e-3
  policy_kwargs: "dict(features_extractor_class=importlib.import_module('purl_gym_agents.learning.features').StandardisedEgocentricExtractor, net_arch=[256, 256])"
  env_kwargs: {base_model: kinematic, control_type: twist}

PurlNavigate-v0:
  demonstrations: 20
  dagger_rounds: 4
  dagger_episodes: 10
  epochs: 20
  batch_size: 256
  learning_rate: !!float 1e-3
  policy_kwargs: "dict(features_extractor_class=importlib.import_module('purl_gym_agents.learning.features').StandardisedEgocentricExtractor, net_arch=[256, 256])"
  env_kwargs: {base_model: kinematic, control_type: twist}

PurlCarry-v0:
  demonstrations: 60
  dagger_rounds: 6
  dagger_episodes: 15
  epochs: 20
  batch_size: 256
  learning_rate: !!float 1e-3
  policy_kwargs: "dict(features_extractor_class=importlib.import_module('purl_gym_agents.learning.features').StandardisedEgocentricExtractor, net_arch=[256, 256])"
  env_kwargs: {base_model: kinematic, control_type: twist}

PurlPickAndPlace-v0:
  demonstrations: 60
  dagger_rounds: 6
  dagger_episodes: 15
  epochs: 20
  batch_size: 256
  learning_rate: !!float 1e-3
  policy_kwargs: "dict(features_extractor_class=importlib.import_module('purl_gym_agents.learning.features').StandardisedEgocentricExtractor, net_arch=[256, 256])"
  env_kwargs: {base_model: kinematic, control_type: twist}
