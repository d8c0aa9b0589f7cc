"""The episode meter's three sums on hand-built configurations, written out by hand.

A two-step episode: the platform drives 0.5 m while its heading crosses the +-pi seam (3.0 rad
to -3.0 rad, a turn of 2 pi - 6 = 0.283 rad, not -6 rad) and the lift rises, then backs 0.6 m
while the arm moves. Every component of ``q = (x, y, z, theta, q1..q5)`` changes in some step.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from purl_gym.envs.meter import EpisodeMeter, configuration

TURN = 2 * math.pi - 6.0
"""The heading change from 3.0 rad to -3.0 rad the short way round (rad)."""
Q0 = [1.0, 2.0, 0.3, 3.0, 0.1, 0.2, 0.3, 0.4, 0.5]
Q1 = [1.3, 2.4, 0.4, -3.0, 0.1, 0.2, 0.3, 0.4, 0.5]
Q2 = [0.7, 2.4, 0.4, -3.0, 0.2, 0.0, 0.3, 0.4, 0.55]


def _state(q: list[float]) -> SimpleNamespace:
    """The two fields of a robot state that the meter reads."""
    return SimpleNamespace(platform_pose=np.array(q[:4]), arm_position=np.array(q[4:]))


def test_configuration_is_the_platform_pose_then_the_arm():
    assert configuration(_state(Q1)) == Q1


def test_the_sums_follow_their_definitions():
    meter = EpisodeMeter()
    meter.start(_state(Q0))
    assert meter.info() == {"platform_path_length": 0.0, "joint_displacement_cost": 0.0,
                            "configuration_displacement": 0.0}
    meter.advance(_state(Q1))
    meter.advance(_state(Q2))
    info = meter.info()
    # path: 0.5 m (a 3-4-5 step) then 0.6 m straight back.
    assert info["platform_path_length"] == pytest.approx(1.1, abs=1e-12)
    step1 = 0.3**2 + 0.4**2 + 0.1**2 + TURN**2
    step2 = 0.6**2 + 0.1**2 + 0.2**2 + 0.05**2
    assert info["joint_displacement_cost"] == pytest.approx(step1 + step2, abs=1e-12)
    # q2 - q0 with the heading unwrapped: it turned by TURN, it did not come back by 6 rad.
    total = (-0.3)**2 + 0.4**2 + 0.1**2 + TURN**2 + 0.1**2 + 0.2**2 + 0.05**2
    assert info["configuration_displacement"] == pytest.approx(total, abs=1e-12)


def test_a_new_episode_starts_from_zero_at_its_own_state():
    meter = EpisodeMeter()
    meter.start(_state(Q0))
    meter.advance(_state(Q1))
    meter.start(_state(Q1))
    assert meter.info() == {"platform_path_length": 0.0, "joint_displacement_cost": 0.0,
                            "configuration_displacement": 0.0}
    meter.advance(_state(Q2))
    info = meter.info()
    assert info["platform_path_length"] == pytest.approx(0.6, abs=1e-12)
    step2 = 0.6**2 + 0.1**2 + 0.2**2 + 0.05**2
    assert info["joint_displacement_cost"] == pytest.approx(step2, abs=1e-12)
    assert info["configuration_displacement"] == pytest.approx(step2, abs=1e-12)
