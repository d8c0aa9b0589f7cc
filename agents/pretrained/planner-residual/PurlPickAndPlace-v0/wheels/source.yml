run: pnp-wheels-res-s0
model: best
commit: 2e2972d
seed: 0
method: residual, best evaluation
timesteps: 5000
train_command: purl-gym train --env PurlPickAndPlace-v0 --algo residual --eval-freq
  2500 --eval-episodes 10 --seed 0 --base-model wheels --out runs/pnp-wheels-res-s0
evaluate_command: purl-gym evaluate --model runs/pnp-wheels-res-s0/eval/best_model.zip
  --env PurlPickAndPlace-v0 --episodes 100 --seed 0
success_rate: 0.95
success_ci95:
- 0.8882
- 0.9785
