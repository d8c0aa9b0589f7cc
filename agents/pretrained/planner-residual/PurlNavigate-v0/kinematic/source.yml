run: nav-res-s0
model: best
commit: 2e2972d
seed: 0
method: residual, best evaluation
timesteps: 5000
train_command: purl-gym train --env PurlNavigate-v0 --algo residual --eval-freq 2500
  --eval-episodes 10 --seed 0 --out runs/nav-res-s0
evaluate_command: purl-gym evaluate --model runs/nav-res-s0/eval/best_model.zip --env
  PurlNavigate-v0 --episodes 100 --seed 0
success_rate: 1.0
success_ci95:
- 0.963
- 1.0
