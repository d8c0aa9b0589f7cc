"""A features extractor that gives the learner the goal as the robot sees it.

Every purl-gym goal is a world-frame point (the tool point, the cube) or a platform pose
``(x, y, cos theta, sin theta)``. To act, a policy needs the goal *relative to the platform*:
how far ahead, how far to the side, how much higher, how much to turn. From world-frame
inputs a network has to learn that rotation by the heading itself, which costs many samples.
:class:`EgocentricGoalExtractor` computes it in closed form, from the same dict observation
HER relabels (so a relabelled goal gets its own relative features), and hands it to the
network beside the flattened observation and goals.
"""

from __future__ import annotations

import gymnasium as gym
import torch
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

from purl_gym.envs import observation_slices
from purl_gym.parameters import get_parameters
from purl_gym_agents.learning.residual import PLANNER_ACTION

__all__ = ["CUBE_FIELDS", "EXPERT_RATES", "HEADING_SLICE", "ROBOT_FIELDS", "EgocentricGoalExtractor",
           "LiftStopExtractor", "ObjectFrameExtractor", "PlannerActionExtractor", "RobotFrameExtractor",
           "StandardisedEgocentricExtractor", "egocentric_goal", "in_platform_frame",
           "polar_goal", "posture_features"]

HEADING_SLICE = observation_slices("reach")["heading_cos_sin"]
"""Where ``cos theta, sin theta`` of the platform sit in every task's ``observation`` (every
task's observation starts with the same robot fields)."""


def egocentric_goal(observation: torch.Tensor, achieved_goal: torch.Tensor,
                    desired_goal: torch.Tensor) -> torch.Tensor:
    """``desired_goal - achieved_goal`` in the platform frame, batched over the first axis.

    The planar part is rotated by ``-theta`` (forward, left); a third entry (height) is kept
    as it is. A pose goal ``(x, y, cos, sin)`` gives ``(forward, left, cos, sin)`` of the
    remaining turn instead.
    """
    d = desired_goal - achieved_goal
    planar = in_platform_frame(observation[:, HEADING_SLICE], d[:, :2])
    if desired_goal.shape[1] == 4:  # platform pose: relative heading by the angle difference
        ca, sa = achieved_goal[:, 2:3], achieved_goal[:, 3:4]
        cg, sg = desired_goal[:, 2:3], desired_goal[:, 3:4]
        rest = torch.cat([cg * ca + sg * sa, sg * ca - cg * sa], dim=1)
    else:
        rest = d[:, 2:]
    return torch.cat([planar, rest], dim=1)


def in_platform_frame(heading: torch.Tensor, vector: torch.Tensor) -> torch.Tensor:
    """A world-frame vector (2 or 3 entries, batched) in the platform frame: its planar part
    rotated by ``-theta`` (forward, left), a third entry (height) kept as it is; ``heading``
    holds ``cos theta, sin theta``."""
    c, s = heading[:, :1], heading[:, 1:]
    forward = c * vector[:, :1] + s * vector[:, 1:2]
    left = -s * vector[:, :1] + c * vector[:, 1:2]
    return torch.cat([forward, left, vector[:, 2:]], dim=1)


def polar_goal(egocentric: torch.Tensor) -> torch.Tensor:
    """The planar part ``(forward, left)`` of :func:`egocentric_goal` in polar form: distance
    ``e``, ``log(e + 1 mm)``, and ``cos alpha, sin alpha`` of the bearing ``alpha`` (``1, 0``
    at ``e = 0``), the coordinates of the posture law (31)-(35)."""
    planar = egocentric[:, :2]
    e = planar.norm(dim=1, keepdim=True)
    bearing = torch.where(e > 1e-9, planar / e.clamp(min=1e-9),
                          torch.tensor([1.0, 0.0], dtype=planar.dtype))
    return torch.cat([e, torch.log(e + 1e-3), bearing], dim=1)


def posture_features(achieved: torch.Tensor, desired: torch.Tensor) -> torch.Tensor:
    """The polar errors ``(e, alpha, theta)`` of the posture law (31)-(35) between a platform
    pose and a goal pose, both ``(x, y, cos, sin)``, as
    :func:`~purl_gym_agents.control.posture.posture_errors` computes them, with ``log(e + 1 mm)``
    and ``cos alpha, sin alpha``: the coordinates in which the law is smooth away from
    ``alpha = +-pi``."""
    cg, sg = desired[:, 2:3], desired[:, 3:4]
    rx, ry = achieved[:, :1] - desired[:, :1], achieved[:, 1:2] - desired[:, 1:2]
    dx, dy = cg * rx + sg * ry, -sg * rx + cg * ry  # Rz(-theta_g) (p - g)
    e = torch.hypot(dx, dy)
    theta = torch.atan2(-dy, -dx)
    ca, sa = achieved[:, 2:3], achieved[:, 3:4]
    turned = torch.atan2(sa * cg - ca * sg, ca * cg + sa * sg)  # phi - theta_g
    alpha = torch.atan2(torch.sin(theta - turned), torch.cos(theta - turned))
    return torch.cat([e, torch.log(e + 1e-3), alpha, theta, torch.cos(alpha), torch.sin(alpha)],
                     dim=1)


class EgocentricGoalExtractor(BaseFeaturesExtractor):
    """Flattened ``observation``, ``achieved_goal``, ``desired_goal`` plus :func:`egocentric_goal`.

    Use it with SB3's ``MultiInputPolicy`` on any purl-gym goal environment::

        policy_kwargs=dict(features_extractor_class=EgocentricGoalExtractor)
    """

    def __init__(self, observation_space: gym.spaces.Dict) -> None:
        keys = ("observation", "achieved_goal", "desired_goal")
        if not isinstance(observation_space, gym.spaces.Dict) or \
                any(k not in observation_space.spaces for k in keys):
            raise ValueError(f"EgocentricGoalExtractor needs a Dict space with keys {keys}, "
                             f"got {observation_space}")
        obs_dim = observation_space["observation"].shape[0]
        goal_dim = observation_space["desired_goal"].shape[0]
        if obs_dim < HEADING_SLICE.stop or goal_dim not in (3, 4):
            raise ValueError(f"expected a purl-gym observation (>= {HEADING_SLICE.stop} "
                             f"entries) and a 3- or 4-entry goal, got {obs_dim} and {goal_dim}")
        super().__init__(observation_space, features_dim=obs_dim + 3 * goal_dim)

    def forward(self, observations: dict[str, torch.Tensor]) -> torch.Tensor:
        obs = observations["observation"]
        achieved, desired = observations["achieved_goal"], observations["desired_goal"]
        return torch.cat([obs, achieved, desired, egocentric_goal(obs, achieved, desired)],
                         dim=1)


class StandardisedEgocentricExtractor(EgocentricGoalExtractor):
    """:class:`EgocentricGoalExtractor`'s features, each shifted and scaled to zero mean and unit
    spread by statistics of a data set (:meth:`standardise`; identity until then), then clipped
    to +-:attr:`CLIP` as stable-baselines3's ``VecNormalize`` does.

    A feature that barely varies in the data (a joint at rest in every demonstration) keeps the
    scale :attr:`SCALE_FLOOR`: dividing by its tiny spread would turn the first deviation the
    learner makes into a huge input, and the network's output into saturated actions.

    The statistics are buffers of the module, so they are saved and loaded with the policy.
    Behaviour cloning uses it (the observation mixes metres, radians and m/s up to +-200); the
    RL files keep the plain extractor, whose statistics would drift with the replay buffer.
    """

    CLIP = 10.0
    SCALE_FLOOR = 0.01

    def __init__(self, observation_space: gym.spaces.Dict) -> None:
        super().__init__(observation_space)
        sample = {k: torch.as_tensor(space.sample()[None]) for k, space in
                  observation_space.spaces.items()}
        self._features_dim = int(self.raw(sample).shape[1])
        self.register_buffer("shift", torch.zeros(self.features_dim))
        self.register_buffer("scale", torch.ones(self.features_dim))

    def raw(self, observations: dict[str, torch.Tensor]) -> torch.Tensor:
        """The features before standardisation."""
        return super().forward(observations)

    @torch.no_grad()
    def standardise(self, observations: dict[str, torch.Tensor]) -> None:
        """Set the shift and scale to the mean and standard deviation of the features of
        ``observations`` (a batch), the scale at least :attr:`SCALE_FLOOR`."""
        features = self.raw(observations)
        self.shift.copy_(features.mean(dim=0))
        self.scale.copy_(features.std(dim=0).clamp(min=self.SCALE_FLOOR))

    def forward(self, observations: dict[str, torch.Tensor]) -> torch.Tensor:
        standard = (self.raw(observations) - self.shift) / self.scale
        return standard.clamp(-self.CLIP, self.CLIP)


ROBOT_FIELDS = tuple(observation_slices("reach")[name] for name in (
    "lift_height", "arm_position", "gripper_opening"))
"""The entries of every task's ``observation`` that do not depend on where the platform
stands or faces, less the rates: the lift, the arm joints and the gripper opening. A clone
that sees the wheel or joint rates learns to repeat its last action (they follow it from step
to step in every demonstration, the "copycat" shortcut of Wen et al. 2020)."""


class RobotFrameExtractor(StandardisedEgocentricExtractor):
    """The observation as the robot sees it: :data:`ROBOT_FIELDS`, the goal in the platform
    frame (:func:`egocentric_goal`) and in polar form (a pose goal's :func:`posture_features`,
    a point goal's :func:`polar_goal`), standardised as :class:`StandardisedEgocentricExtractor`
    does. No world-frame position or heading enters,
    so what is learned at one place holds at every other: Reach's and Navigate's feedback laws
    are functions of these features alone (a task whose observation carries more, such as a
    cube's world position, needs the other extractors)."""

    def raw(self, observations: dict[str, torch.Tensor]) -> torch.Tensor:
        obs = observations["observation"]
        achieved, desired = observations["achieved_goal"], observations["desired_goal"]
        ego = egocentric_goal(obs, achieved, desired)
        polar = posture_features(achieved, desired) if desired.shape[1] == 4 else polar_goal(ego)
        return torch.cat([*(obs[:, s] for s in ROBOT_FIELDS), ego, polar], dim=1)


class LiftStopExtractor(RobotFrameExtractor):
    """:class:`RobotFrameExtractor`'s features plus where the lift stands against its stops:
    ``clip((z - z_min) / d, 0, 1)`` and ``clip((z_max - z) / d, 0, 1)`` with ``d`` =
    :attr:`MARGIN`, 0 at a stop and 1 from ``d`` away (the stops of the default robot,
    :func:`purl_gym.parameters.get_parameters`).

    At the top of its travel the feedback planner's Reach law hands the height over from the
    lift to the arm (lift command 0, the shoulder at full rate); the lift height alone,
    standardised over the whole travel, puts that switch inside a small fraction of one unit,
    where a memoryless network interpolates between the two sides and stalls with the lift at
    its stop (docs/learners.md)."""

    MARGIN = 0.01
    LIFT = observation_slices("reach")["lift_height"]
    STOPS = get_parameters().lift_range

    def raw(self, observations: dict[str, torch.Tensor]) -> torch.Tensor:
        z = observations["observation"][:, self.LIFT]
        low, high = self.STOPS
        stops = torch.cat([z - low, high - z], dim=1) / self.MARGIN
        return torch.cat([super().raw(observations), stops.clamp(0.0, 1.0)], dim=1)


_CARRY_SLICES = observation_slices("carry")
CUBE_FIELDS = tuple(_CARRY_SLICES[name] for name in (
    "platform_position", "object_position", "object_orientation", "object_relative_position"))
"""Where the platform's position, the cube's centre, its orientation (``x, y, z, w``) and the
cube minus the tool point sit in the ``observation`` of Carry and PickAndPlace (the cube's
fields follow the robot's in both)."""
EXPERT_RATES = tuple(_CARRY_SLICES[name] for name in ("platform_velocity", "gripper_velocity"))
"""The rates the feedback planner reads: the platform's forward speed, lift speed and yaw
rate, and the finger opening's rate (its hysteresis between phases and the way a drive goes
on; :mod:`purl_gym_agents.policies.feedback.observed`)."""


class ObjectFrameExtractor(RobotFrameExtractor):
    """:class:`RobotFrameExtractor`'s features plus the cube and its target as the robot sees
    them, for Carry and PickAndPlace, standardised in the same way.

    Beside the robot's own fields and the cube's way to the target in the platform frame
    (``desired_goal - achieved_goal``, the cube being the achieved goal), the features hold:
    the cube minus the tool point and the cube minus the platform, both in the platform frame
    (whether the fingers hold it, how far away a free one lies); the target minus the
    platform, in the platform frame and in the world's axes, and the target's height (where
    the stand is, whose faces are square to the world's axes, as every table's are); the
    heading ``cos theta, sin theta`` (the platform's turn against those faces); and the cube's
    yaw against the heading as ``cos 4 phi, sin 4 phi`` (a cube looks the same after every
    quarter turn); the rates the feedback planner reads (:data:`EXPERT_RATES`), without
    which the learner cannot tell what its expert does: which way a turn or a drive in goes
    on, whether the fingers are closing. No world position enters, so the features are the
    same wherever in the world the task is played.
    """

    def __init__(self, observation_space: gym.spaces.Dict) -> None:
        spaces = observation_space.spaces if isinstance(observation_space, gym.spaces.Dict) \
            else {}
        size = spaces["observation"].shape[0] if "observation" in spaces else None
        goal = spaces.get("desired_goal")
        if size != _CARRY_SLICES["object_relative_position"].stop or goal is None or \
                goal.shape != (3,):
            raise ValueError(f"ObjectFrameExtractor needs the observation of Carry or "
                             f"PickAndPlace ({_CARRY_SLICES['object_relative_position'].stop} "
                             f"entries, a 3-entry goal), got an observation of {size} entries")
        super().__init__(observation_space)

    def raw(self, observations: dict[str, torch.Tensor]) -> torch.Tensor:
        obs, desired = observations["observation"], observations["desired_goal"]
        heading = obs[:, HEADING_SLICE]
        platform, cube, quaternion, to_cube = (obs[:, s] for s in CUBE_FIELDS)
        qx, qy, qz, qw = quaternion.unbind(dim=1)
        yaw = torch.atan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))[:, None]
        phi = 4 * (yaw - torch.atan2(heading[:, 1:], heading[:, :1]))
        to_target = desired[:, :2] - platform
        from_platform = torch.cat([cube[:, :2] - platform, cube[:, 2:]], dim=1)
        return torch.cat([super().raw(observations), in_platform_frame(heading, to_cube),
                          in_platform_frame(heading, from_platform),
                          in_platform_frame(heading, to_target), to_target, desired[:, 2:],
                          heading, torch.cos(phi), torch.sin(phi),
                          *(obs[:, s] for s in EXPERT_RATES)], dim=1)


class PlannerActionExtractor(EgocentricGoalExtractor):
    """:class:`EgocentricGoalExtractor`'s features plus the planner's proposed action, for the
    residual learner (:class:`purl_gym_agents.learning.residual.ResidualPlannerEnv`, whose observation
    carries it under ``planner_action``)."""

    def __init__(self, observation_space: gym.spaces.Dict) -> None:
        super().__init__(observation_space)
        if PLANNER_ACTION not in observation_space.spaces:
            raise ValueError(f"PlannerActionExtractor needs the key {PLANNER_ACTION!r} of the residual "
                             f"env's observation, got {observation_space}")
        self._features_dim += observation_space[PLANNER_ACTION].shape[0]

    def forward(self, observations: dict[str, torch.Tensor]) -> torch.Tensor:
        return torch.cat([super().forward(observations), observations[PLANNER_ACTION]], dim=1)
