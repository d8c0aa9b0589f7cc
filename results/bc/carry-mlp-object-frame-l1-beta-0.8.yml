# purl-gym train --algo bc --hyperparams results/bc/carry-mlp-object-frame-l1-beta-0.8.yml: one measured variant of agents/hyperparams/bc.yml (docs/learners.md)
PurlCarry-v0:
  expert: feedback-planner
  loss: l1
  demonstrations: 100
  dagger_rounds: 15
  dagger_episodes: 30
  dagger_beta: 0.8
  epochs: 10
  batch_size: 256
  learning_rate: !!float 1e-3
  policy_kwargs: "dict(features_extractor_class=ObjectFrameExtractor, net_arch=[256, 256])"
  env_kwargs: {base_model: kinematic, control_type: twist}
