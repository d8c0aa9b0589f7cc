# purl-gym train --algo bc --hyperparams results/bc/carry-mlp-object-frame-l1-beta-0.8-512x3-4-rounds-rate-twins-2.yml: one measured variant of agents/hyperparams/bc.yml (docs/learners.md)
PurlCarry-v0:
  expert: feedback-planner
  loss: l1
  demonstrations: 100
  dagger_rounds: 4
  dagger_episodes: 30
  dagger_beta: 0.8
  rate_twins: 2
  epochs: 10
  batch_size: 256
  learning_rate: !!float 1e-3
  policy_kwargs: "dict(features_extractor_class=ObjectFrameExtractor, net_arch=[512, 512, 512])"
  env_kwargs: {base_model: kinematic, control_type: twist}
