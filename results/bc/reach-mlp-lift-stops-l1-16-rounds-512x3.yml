# purl-gym train --algo bc --hyperparams results/bc/reach-mlp-lift-stops-l1-16-rounds.yml: one measured variant of agents/hyperparams/bc.yml (docs/learners.md)
PurlReach-v0:
  expert: feedback-planner
  loss: l1
  demonstrations: 50
  dagger_rounds: 16
  dagger_episodes: 20
  epochs: 10
  batch_size: 256
  learning_rate: !!float 1e-3
  policy_kwargs: "dict(features_extractor_class=LiftStopExtractor, net_arch=[512, 512, 512])"
  env_kwargs: {base_model: kinematic, control_type: twist}
