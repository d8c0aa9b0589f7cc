env_id: PurlReach-v0
algo: sac
seed: 0
timesteps: 60000
n_envs: 1
her: true
env_kwargs:
  base_model: kinematic
  control_type: twist
torch_threads: 1
demonstrations: 0
backend: torch
hyperparams:
  buffer_size: 300000
  batch_size: 256
  gamma: 0.98
  learning_rate: 0.001
  learning_starts: 1000
  tau: 0.05
  replay_buffer_class: HerReplayBuffer
  replay_buffer_kwargs:
    goal_selection_strategy: future
    n_sampled_goal: 4
  policy_kwargs:
    features_extractor_class: EgocentricGoalExtractor
    net_arch:
    - 64
    - 64
    optimizer_kwargs:
      fused: true
    use_sde: false
policy: MultiInputPolicy
versions:
  purl-gym: 0.1.0
  stable-baselines3: 2.9.2
  torch: 2.13.0+cpu
numerics:
  MKL_CBWR: AVX2
  ATEN_CPU_CAPABILITY: avx2
  torch: 2.13.0+cpu
  torch_cpu_capability: AVX2
  torch_threads: 1
  machine: x86_64
  processor: Intel(R) Xeon(R) Processor @ 2.00GHz
