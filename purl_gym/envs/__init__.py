"""The environments: :class:`PurlEnv` (simulation + robot + task) and its four registered
task classes, the observation layout, and the MK robot's one-step motion-pattern problem.

Modules: :mod:`~purl_gym.envs.core` (the env junction), :mod:`~purl_gym.envs.purl` (the
registered classes and their documentation), :mod:`~purl_gym.envs.spaces` (observation
layout), :mod:`~purl_gym.envs.reward`, :mod:`~purl_gym.envs.randomisation`,
:mod:`~purl_gym.envs.meter`, :mod:`~purl_gym.envs.watchdog`, :mod:`~purl_gym.envs.rendering`,
:mod:`~purl_gym.envs.replay`, :mod:`~purl_gym.envs.mk_motion_pattern`.
"""

from purl_gym.envs.core import OPTIONS, REWARD_TYPES, PurlEnv
from purl_gym.envs.mk_motion_pattern import MKMotionPatternEnv
from purl_gym.envs.purl import PurlCarryEnv, PurlNavigateEnv, PurlPickAndPlaceEnv, PurlReachEnv
from purl_gym.envs.spaces import (
    FIELD_DESCRIPTIONS,
    OBSERVATION_FIELDS,
    ROBOT_OBSERVATION_FIELDS,
    observation_slices,
    split_observation,
)
from purl_gym.robots.actions import ACTION_FIELDS, CONTROL_TYPES, Command
from purl_gym.tasks import TASKS

__all__ = [
    "ACTION_FIELDS",
    "CONTROL_TYPES",
    "FIELD_DESCRIPTIONS",
    "OBSERVATION_FIELDS",
    "OPTIONS",
    "REWARD_TYPES",
    "ROBOT_OBSERVATION_FIELDS",
    "TASKS",
    "Command",
    "MKMotionPatternEnv",
    "PurlCarryEnv",
    "PurlEnv",
    "PurlNavigateEnv",
    "PurlPickAndPlaceEnv",
    "PurlReachEnv",
    "observation_slices",
    "split_observation",
]
