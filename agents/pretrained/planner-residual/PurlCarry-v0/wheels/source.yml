run: carry-wheels-res-s1
model: best
commit: 2e2972d
seed: 1
method: residual, best evaluation
timesteps: 5000
train_command: purl-gym train --env PurlCarry-v0 --algo residual --eval-freq 2500
  --eval-episodes 10 --seed 1 --base-model wheels --out runs/carry-wheels-res-s1
evaluate_command: purl-gym evaluate --model runs/carry-wheels-res-s1/eval/best_model.zip
  --env PurlCarry-v0 --episodes 100 --seed 0
success_rate: 1.0
success_ci95:
- 0.963
- 1.0
