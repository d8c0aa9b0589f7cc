run: bc-navigate-mlp-robot-frame-l1-wheels-s0
model: final
commit: 21f5090
seed: 0
method: bc+dagger, feedback-planner, RobotFrameExtractor, l1
timesteps: 52500
train_command: purl-gym train --env PurlNavigate-v0 --algo bc --hyperparams results/bc/navigate-mlp-robot-frame-l1.yml
  --eval-episodes 10 --seed 0 --base-model wheels --out runs/bc-navigate-mlp-robot-frame-l1-wheels-s0
evaluate_command: purl-gym evaluate --model runs/bc-navigate-mlp-robot-frame-l1-wheels-s0/model.zip
  --env PurlNavigate-v0 --episodes 100 --seed 0
success_rate: 1.0
success_ci95:
- 0.963
- 1.0
steps_to_success: 85.26
final_distance_m: 0.0031
