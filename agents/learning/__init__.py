"""Learning methods: the algorithm registry, hyperparameters, stable-baselines3 and sb3-contrib
training, the JAX learner, residual learning on the planner, demonstrations and imitation."""
