env_id: PurlReach-v0
algo: sac
method: bc+dagger
seed: 0
env_kwargs:
  base_model: kinematic
  control_type: twist
torch_threads: 1
eval_episodes: 10
hyperparams:
  expert: feedback-planner
  loss: l1
  near_goal_weight: 0.0
  history: 1
  chunk: 1
  ensemble_decay: 0.01
  dagger_beta: 0.0
  finetune_steps: 0
  finetune_algo: null
  finetune_warmup: 5000
  finetune_std: 0.1
  finetune_demos: 50
  demonstrations: 50
  dagger_rounds: 16
  dagger_episodes: 20
  epochs: 10
  batch_size: 256
  learning_rate: 0.001
  policy_kwargs:
    features_extractor_class: LiftStopExtractor
    net_arch:
    - 256
    - 256
  env_kwargs:
    base_model: kinematic
    control_type: twist
versions:
  purl-gym: 0.1.0
  stable-baselines3: 2.9.2
  sb3-contrib: 2.9.2
  torch: 2.13.0+cpu
  numpy: 2.4.6
  gymnasium: 1.4.0
  pybullet: 3.2.7
numerics:
  MKL_CBWR: AVX2
  ATEN_CPU_CAPABILITY: avx2
  torch: 2.13.0+cpu
  torch_cpu_capability: AVX2
  torch_threads: 1
  machine: x86_64
  processor: AMD EPYC
demonstration_success: 1.0
timesteps: 55500
