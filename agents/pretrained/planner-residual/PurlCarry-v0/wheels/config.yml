env_id: PurlCarry-v0
algo: residual
seed: 1
timesteps: 5000
n_envs: 1
her: false
env_kwargs:
  base_model: wheels
  control_type: twist
torch_threads: 1
demonstrations: 0
demo_ratio: null
backend: torch
hyperparams:
  buffer_size: 300000
  batch_size: 256
  gamma: 0.99
  learning_rate: 0.0003
  learning_starts: 1000
  tau: 0.005
  policy_kwargs:
    features_extractor_class: PlannerActionExtractor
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
  sb3-contrib: 2.9.2
  torch: 2.13.0+cpu
numerics:
  MKL_CBWR: AVX2
  ATEN_CPU_CAPABILITY: avx2
  torch: 2.13.0+cpu
  torch_cpu_capability: AVX2
  torch_threads: 1
  machine: x86_64
  processor: AMD EPYC
residual_scale: 0.5
residual_penalty: 4.0
