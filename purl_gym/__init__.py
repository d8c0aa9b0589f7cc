"""purl-gym: Gymnasium environments for the PURL-II mobile manipulator.

Importing the package registers the environments (``gym.make("PurlReach-v0")``, or
``gym.make("purl_gym:PurlReach-v0")`` without importing it first). The import stays light:
the environment modules (PyBullet) load only when an environment is made.
"""

import gymnasium as _gym

__version__ = "0.1.0"

# id -> (entry point, max_episode_steps, kwargs)
_REGISTRATIONS = {
    "PurlReach-v0": ("purl_gym.envs:PurlReachEnv", 150, {}),
    "PurlReachDense-v0": ("purl_gym.envs:PurlReachEnv", 150, {"reward_type": "dense"}),
    "PurlCarry-v0": ("purl_gym.envs:PurlCarryEnv", 500, {}),
    "PurlCarryDense-v0": ("purl_gym.envs:PurlCarryEnv", 500, {"reward_type": "dense"}),
    "PurlPickAndPlace-v0": ("purl_gym.envs:PurlPickAndPlaceEnv", 400, {}),
    "PurlPickAndPlaceDense-v0": ("purl_gym.envs:PurlPickAndPlaceEnv", 400, {"reward_type": "dense"}),
    "PurlNavigate-v0": ("purl_gym.envs:PurlNavigateEnv", 250, {}),
    "PurlNavigateDense-v0": ("purl_gym.envs:PurlNavigateEnv", 250, {"reward_type": "dense"}),
}

for _id, (_entry, _steps, _kwargs) in _REGISTRATIONS.items():
    if _id not in _gym.registry:
        _gym.register(id=_id, entry_point=_entry, max_episode_steps=_steps, kwargs=_kwargs)

# The MK robot's motion-pattern problem (Tables 1-4 of the measures paper), a one-step env.
if "MKMotionPattern-v0" not in _gym.registry:
    _gym.register(id="MKMotionPattern-v0", entry_point="purl_gym.mk_env:MKMotionPatternEnv")

ENV_IDS: tuple[str, ...] = (*_REGISTRATIONS, "MKMotionPattern-v0")
"""Every id registered on import: the eight PURL-II task environments (``Purl*``), then
``MKMotionPattern-v0``."""

__all__ = ["ENV_IDS", "__version__"]
