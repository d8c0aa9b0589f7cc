"""The papers' scenarios as data (``docs/papers/purl2.md`` §8).

A :class:`Scenario` fixes the start state and the goal of one of the PURL-II paper's
simulations (Figs. 10-12) or experiments (exp1, exp2), and records what the paper reports so
that reproductions can print ours beside theirs. Environments accept them through
``reset(options={"scenario": name})``.

Angles are stored in radians; the ``reported`` dictionaries keep the paper's printed values
(degrees where the paper prints degrees) under self-describing keys.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["SCENARIOS", "Scenario", "get_scenario"]


def _deg(*values: float) -> tuple[float, ...]:
    return tuple(math.radians(v) for v in values)


@dataclass(frozen=True)
class Scenario:
    """One scenario of the PURL-II paper.

    Attributes
    ----------
    name
        ``fig10``, ``fig11``, ``fig12``, ``exp1`` or ``exp2``.
    geometry
        Robot parameter set the paper used: ``paper-sim`` (Figs. 10-12) or ``purl2``.
    task
        ``reach`` (bring the tool point to ``goal``) or ``carry`` (carry the held object to
        ``goal`` and release it there).
    platform_start
        ``(x, y, z, theta)`` at the start; ``z = None`` where the paper does not print it
        (then the lift height is chosen so the tool point has ``ee_start_height``).
    arm_start
        ``q1..q5`` at the start (q4 = q5 = 0 where the paper plans with three joints).
    goal
        The desired point of action ``(x, y, z)`` in the world frame.
    ee_start_height
        Tool-point height at the start, for scenarios that give it instead of the lift height.
    planned_joints
        Number of arm joints the paper's planner uses (3: q1..q3, the wrist centre).
    reported
        The paper's printed results.
    notes
        What is uncertain about this reading.
    """

    name: str
    geometry: str
    task: str
    platform_start: tuple[float, float, float | None, float]
    arm_start: tuple[float, float, float, float, float]
    goal: tuple[float, float, float]
    ee_start_height: float | None = None
    planned_joints: int = 3
    reported: dict[str, object] = field(default_factory=dict)
    notes: str = ""

    @property
    def goal_array(self) -> np.ndarray:
        """The goal as a float array of shape (3,)."""
        return np.asarray(self.goal, dtype=float)

    def start_pose(self) -> np.ndarray:
        """Platform start ``(x, y, z, theta)``, the lift height resolved from ``ee_start_height``
        (with the forward kinematics of :attr:`geometry`) where the paper does not print it."""
        x, y, z, theta = self.platform_start
        if z is None:
            from purl_gym.kinematics import arm_position

            z = self.ee_start_height - float(arm_position(np.asarray(self.arm_start), self.geometry)[2])
        return np.array([x, y, z, theta], dtype=float)


SCENARIOS: dict[str, Scenario] = {
    s.name: s
    for s in (
        Scenario(
            name="fig10",
            geometry="paper-sim",
            task="reach",
            # The paper's planar case: a 2-link arm (link-2 angle q1 - q2) on a platform that
            # translates without turning. On PURL-II that plane is the vertical shoulder plane:
            # the planar (q1, q2) are (q2, q3) at waist angle 0 and the planar (x, y) are the
            # world (x, z), so the platform translates forward and with the lift. The printed
            # start point of action (0.866, 1.666) is exactly the Fig. 11 start posture in that
            # plane, arm (60, 90) deg on a platform at (-0.5, 1.3): read as the start.
            platform_start=(-0.5, 0.0, 1.3, 0.0),
            arm_start=(0.0, *_deg(60.0, 90.0), 0.0, 0.0),
            goal=(0.0, 0.0, 0.0),
            reported={"arm_deg": (36.22, 79.28), "platform_xy": (-1.54, 0.09),
                      "start_point_of_action": (0.866, 1.666)},
            notes="Planar case mapped to the shoulder plane: planar (x, y) = world (x, z), planar "
                  "(q1, q2) = (q2, q3). The start reproduces the printed start point with round "
                  "values; the printed optimum is not a stationary point of (29) from it for any "
                  "positive weights (see docs/planner.md).",
        ),
        Scenario(
            name="fig11",
            geometry="paper-sim",
            task="reach",
            platform_start=(-1.0, -1.0, 1.3, math.radians(60.0)),
            arm_start=(*_deg(18.0, 60.0, 90.0), 0.0, 0.0),
            goal=(1.0, 0.5, 0.7),
            reported={"platform": (0.04, -0.50, 1.14, 44.1), "arm_deg": (1.99, 25.57, 86.63)},
            notes="The authors' weights are not printed; the reported optimum is stationary "
                  "for some positive diagonal W_m (docs/papers/purl2.md §4.8).",
        ),
        Scenario(
            name="fig12",
            geometry="paper-sim",
            task="reach",
            # The start is not printed; the text keeps a tuple tail "105.88 deg" and a
            # "desired point of action (-0.95, 1.07, 0.64)" that is not the goal. With W = I,
            # every start platform position (x, y, z) determines the start heading and arm for
            # which the reported optimum is a stationary point of (29): theta_i = theta_f -
            # (SP)^T dp, q_i = q_f - (R J_v)^T dp with dp = X_m,f - X_m,i (gradient 23). Taking
            # the printed point as the start point of action as well fixes the start, but puts
            # the lift at 0.574 m, below the paper-sim range [0.7, 1.3] the env resets into. The
            # start used is the one of that family with the lift in range whose point of action
            # lies closest to the printed point: the lift on its lower stop (0.70 m, the
            # optimum's lift too), point of action (-1.087, 1.337, 0.798), 0.339 m from it. The
            # stationary point is the printed heading and arm with the platform from (25),
            # (0.2693, -0.5615, 0.7049): the printed platform to its rounding (1 cm). The start
            # satisfies the optimality identity theta - q1 = -118.64 deg (docs/papers/purl2.md §4.7), and the
            # gradient method from it returns to the reported optimum.
            platform_start=(-0.69105, -0.24038, 0.70, math.radians(-187.2710)),
            arm_start=(*_deg(-68.6310, 38.8884, 70.8905), 0.0, 0.0),
            goal=(-1.0, -1.0, 1.3),
            reported={"platform": (0.27, -0.56, 0.70, -139.79), "arm_deg": (-21.15, 66.64, 85.48),
                      "start_fragments": {"tuple_tail_deg": 105.88,
                                          "desired_point": (-0.95, 1.07, 0.64)}},
            notes="Caption prints goal (-1, -1, -1.3): sign typo. The start is implied by W = I "
                  "optimality at the reported optimum, with the lift at the lower stop of the "
                  "paper-sim range and the point of action as close as that allows (0.34 m) to "
                  "the text's (-0.95, 1.07, 0.64), which as the start point itself would need a "
                  "0.574 m lift; the 105.88 deg fragment matches none of its values.",
        ),
        Scenario(
            name="exp1",
            geometry="purl2",
            task="carry",
            platform_start=(0.0, 0.0, None, 0.0),
            arm_start=(*_deg(18.0, 60.0, 90.0), 0.0, 0.0),
            goal=(1.0, 1.5, 0.5),
            ee_start_height=1.30,
            planned_joints=5,
            reported={"W": (10.0, 10.0, 2.66), "heading_deg": 88.16,
                      "arm_final_deg": (-6.45, 9.87, 34.92), "wheels_m": (1.2, 1.9),
                      "final_point_of_action": (1.2, 1.5, 0.8), "final_error_m": (0.2, 0.0, 0.3),
                      "start_point_of_action": (0.02, 0.04, 1.30)},
            notes="The printed start point (0.02, 0.04, 1.30) is inconsistent with the arm "
                  "joints; only its height fixes the lift (docs/papers/purl2.md §2.6).",
        ),
        Scenario(
            name="exp2",
            geometry="purl2",
            task="carry",
            platform_start=(0.0, 0.0, None, 0.0),
            arm_start=(*_deg(18.0, 60.0, 90.0), 0.0, 0.0),
            goal=(3.0, 3.0, 0.5),
            ee_start_height=1.30,
            planned_joints=5,
            reported={"reached": (2.72, 2.85, 0.43), "error_m": 0.33, "start": (0.0, 0.0, 0.5)},
            notes="The paper's 'initial position (0, 0, 0.5)' does not say whether it is the "
                  "platform or the point of action; the experiment-1 start is used.",
        ),
    )
}


def get_scenario(name: str) -> Scenario:
    """Return the scenario called ``name``.

    Raises
    ------
    ValueError
        If ``name`` is not a known scenario.
    """
    try:
        return SCENARIOS[name]
    except (KeyError, TypeError):
        known = ", ".join(repr(k) for k in SCENARIOS)
        raise ValueError(f"unknown scenario {name!r}; expected one of {known}") from None
