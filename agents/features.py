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

__all__ = ["HEADING_SLICE", "EgocentricGoalExtractor", "egocentric_goal"]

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
    heading = observation[:, HEADING_SLICE]
    c, s = heading[:, :1], heading[:, 1:]
    d = desired_goal - achieved_goal
    forward = c * d[:, :1] + s * d[:, 1:2]
    left = -s * d[:, :1] + c * d[:, 1:2]
    if desired_goal.shape[1] == 4:  # platform pose: relative heading by the angle difference
        ca, sa = achieved_goal[:, 2:3], achieved_goal[:, 3:4]
        cg, sg = desired_goal[:, 2:3], desired_goal[:, 3:4]
        rest = torch.cat([cg * ca + sg * sa, sg * ca - cg * sa], dim=1)
    else:
        rest = d[:, 2:]
    return torch.cat([forward, left, rest], dim=1)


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
