"""The wheeled base against the physics of a servoed differential drive.

Bounds, and why they are what they are:

* The wheel PID (eqs. 38-39) has integral action, so once the wheels have spun up their mean
  rate over a window equals the target ``nu / r``, up to the servo's ripple. The spin-up takes
  about 0.3 s (8 control steps) from rest, so the windows below start at 0.4 s (step 10) and
  run 0.6 s. The steady tracking error of the servo is 5 % of the target (0.3 rad/s of about
  6 rad/s, ``test_wheeled_base_tracks_commanded_wheel_rates``): that is :data:`SERVO`.
* Rolling without slip, the platform moves ``r_physical`` per radian of wheel turn (eq. 26a).
  At a constant commanded speed the wheels transmit only the rolling resistance, far below the
  friction limit ``mu m g``, so slip adds nothing measurable to the 5 %.
* The controller, the action scaling and the target rates use the nominal radius ``r``; a
  wheel radius error makes the physical radius ``f r``. The servo still turns the wheels at
  ``nu / r``, so the platform moves ``f nu`` - not ``f^2 nu``, which it would if the odometry
  factor of the kinematic base were applied to the wheeled base as well. The factors drawn
  below differ from 1 by at least 0.25, so ``f^2`` misses ``f`` by 25 % or more, five times
  :data:`SERVO`.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import purl_gym  # noqa: F401  (registers the ids)
from purl_gym.envs import split_observation

SERVO = 0.05
"""Relative tracking error of the wheel servo in steady state (see the module docstring)."""
START, END = 10, 25
"""The steady window: control steps 10 to 25 (0.4 s to 1.0 s after the start from rest)."""
FORWARD = np.array([0.5, 0.5, 0, 0, 0, 0, 0, 0, 0], np.float32)
"""Both wheels at half their rate limit: 0.5 * 12 rad/s = 6 rad/s, 0.45 m/s with r = 0.075 m."""


def _window(env, seed: int, action: np.ndarray) -> tuple[float, float, float]:
    """Reset with ``seed``, drive ``action``; the window's forward displacement (m), mean
    forward velocity (m/s) and the episode's wheel radius factor."""
    obs, _ = env.reset(seed=seed)
    factor = env.unwrapped.robot.wheel_radius_factor
    positions, velocities = [], []
    for step in range(END):
        obs, *_ = env.step(action)
        fields = split_observation(obs, "navigate")
        if step + 1 >= START:
            positions.append(fields["platform_position"].copy())
            heading = fields["heading_cos_sin"].copy()
        if step + 1 > START:
            velocities.append(float(fields["platform_velocity"][0]))
    forward = float((positions[-1] - positions[0]) @ heading)  # the heading stays put: no turn
    return forward, float(np.mean(velocities)), factor


@pytest.mark.parametrize("control_type", ["joints", "twist"])
def test_wheeled_forward_speed_matches_the_action_scaling(control_type):
    # joints: both wheels at 0.5 * 12 rad/s -> 0.45 m/s; twist: nu = 0.5 * 0.9 m/s.
    action = FORWARD if control_type == "joints" else np.array([0.5, 0, 0, 0, 0, 0, 0, 0, 0],
                                                               np.float32)
    env = gym.make("PurlNavigate-v0", base_model="wheels", control_type=control_type)
    seconds = (END - START) * env.unwrapped.control_dt
    forward, velocity, _ = _window(env, 0, action)
    env.close()
    assert forward == pytest.approx(0.45 * seconds, rel=SERVO)
    assert velocity == pytest.approx(0.45, rel=SERVO)


def test_wheel_radius_error_scales_the_wheeled_motion_once():
    env = gym.make("PurlNavigate-v0", base_model="wheels", wheel_radius_error=0.45)
    seconds = (END - START) * env.unwrapped.control_dt
    factors = []
    for seed in (1, 4, 7):  # their factors: about 1.29, 1.27 and 0.55
        forward, velocity, factor = _window(env, seed, FORWARD)
        factors.append(factor)
        assert forward == pytest.approx(0.45 * factor * seconds, rel=SERVO), (seed, factor)
        assert velocity == pytest.approx(0.45 * factor, rel=SERVO), (seed, factor)
    env.close()
    assert min(abs(f - 1.0) for f in factors) >= 0.25  # far enough from 1 to tell f from f^2
