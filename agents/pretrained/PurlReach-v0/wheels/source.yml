run: bc-reach-mlp-lift-stops-l1-16-rounds-wheels-s0
model: final
commit: 21f5090
seed: 0
method: bc+dagger, feedback-planner, LiftStopExtractor, l1
timesteps: 55500
train_command: purl-gym train --env PurlReach-v0 --algo bc --hyperparams results/bc/reach-mlp-lift-stops-l1-16-rounds.yml
  --eval-episodes 10 --seed 0 --base-model wheels --out runs/bc-reach-mlp-lift-stops-l1-16-rounds-wheels-s0
evaluate_command: purl-gym evaluate --model runs/bc-reach-mlp-lift-stops-l1-16-rounds-wheels-s0/model.zip
  --env PurlReach-v0 --episodes 100 --seed 0
success_rate: 0.98
success_ci95:
- 0.93
- 0.9945
steps_to_success: 67.09
final_distance_m: 0.0096
