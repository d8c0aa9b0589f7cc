"""purl-gym: Gymnasium environments for the PURL-II mobile manipulator.

Importing the package registers the environments (``gym.make("PurlReach-v0")``, or
``gym.make("purl_gym:PurlReach-v0")`` without importing it first). The import stays light:
the environment modules (PyBullet) load only when an environment is made.
"""

import gymnasium as _gym

__version__ = "0.1.0"

MAX_EPISODE_STEPS: dict[str, int] = {"reach": 150, "carry": 500, "pick_and_place": 400,
                                     "navigate": 250}
"""Episode length of each task (control steps of 0.04 s), the ids' ``max_episode_steps``."""

_CLASSES = {"reach": "PurlReachEnv", "carry": "PurlCarryEnv",
            "pick_and_place": "PurlPickAndPlaceEnv", "navigate": "PurlNavigateEnv"}
_IDS = {"reach": "PurlReach", "carry": "PurlCarry", "pick_and_place": "PurlPickAndPlace",
        "navigate": "PurlNavigate"}

# id -> (entry point, max_episode_steps, kwargs): sparse and dense reward per task.
_REGISTRATIONS = {
    f"{_IDS[task]}{suffix}-v0": (f"purl_gym.envs:{_CLASSES[task]}", steps, kwargs)
    for task, steps in MAX_EPISODE_STEPS.items()
    for suffix, kwargs in (("", {}), ("Dense", {"reward_type": "dense"}))
}

for _id, (_entry, _steps, _kwargs) in _REGISTRATIONS.items():
    if _id not in _gym.registry:
        _gym.register(id=_id, entry_point=_entry, max_episode_steps=_steps, kwargs=_kwargs)

# The MK robot's motion-pattern problem (Tables 1-4 of the measures paper), a one-step env.
if "MKMotionPattern-v0" not in _gym.registry:
    _gym.register(id="MKMotionPattern-v0", entry_point="purl_gym.envs:MKMotionPatternEnv")

ENV_IDS: tuple[str, ...] = (*_REGISTRATIONS, "MKMotionPattern-v0")
"""Every id registered on import: the eight PURL-II task environments (``Purl*``), then
``MKMotionPattern-v0``."""

__all__ = ["ENV_IDS", "MAX_EPISODE_STEPS", "__version__"]
