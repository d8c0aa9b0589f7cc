"""The PURL-II paper's control methods on the robot model alone: the optimal-configuration
planner and its kernels, the Lyapunov posture law, and the two-phase scheme that joins them."""
