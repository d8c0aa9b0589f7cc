run: reach-60k-s0
model: final
commit: '4219752'
seed: 0
method: sac+her
timesteps: 60000
train_command: purl-gym train --env PurlReach-v0 --algo sac --her --timesteps 60000
  --seed 0 --learner torch --out runs/reach-60k-s0
evaluate_command: purl-gym evaluate --model runs/reach-60k-s0/model.zip --env PurlReach-v0
  --episodes 100 --seed 0
success_rate: 0.9
success_ci95:
- 0.8256
- 0.9448
