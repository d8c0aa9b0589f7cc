"""Seeded rollouts of every PURL-II id in both worlds, pinned bit for bit.

Each rollout resets with seed 0, steps 150 uniform random actions from ``default_rng(0)``
(resetting with seed 1 at step 75 and whenever an episode ends) and hashes every
observation, reward, flag and info dict. A refactoring that changes any simulated number, the
order of random draws or an info key changes a digest. Regenerate the table only for a change
that is meant to alter the environments' behaviour (and then give the ids a new version):
``python tests/test_rollout_pins.py``.

The Navigate rollouts differ in their last bits between machines where numpy dispatches its
kernels with AVX-512 (where the table was made) and machines without it (an AMD EPYC of the
Zen 3 family: these four digests differ there, every other one agrees); numpy's float64
transcendental functions are vectorised differently on the two, the likely cause, not
isolated. Those ids have a second digest for machines without AVX-512.
"""

from __future__ import annotations

import hashlib
import json

import gymnasium as gym
import numpy as np
import pytest

import purl_gym

PURL_IDS = [i for i in purl_gym.ENV_IDS if i.startswith("Purl")]
BASE_MODELS = ("kinematic", "wheels")
STEPS = 150

PINNED = {
    # (id, base_model): SHA-256 of the rollout
    ('PurlReach-v0', 'kinematic'): '3872a353bfa3c83bd4350e4028d20c1697e98872ec64c52c1118a63c67112f91',
    ('PurlReach-v0', 'wheels'): '3dfdd87676aa3c222f38bc746dc4079fd7e7bc67188174788f4473100a4ce7a8',
    ('PurlReachDense-v0', 'kinematic'): '9b3ba780994a837f4e6218c6c98571740eacc43958bfedf30d013b85100ac621',
    ('PurlReachDense-v0', 'wheels'): '4286c85abb2975579fac17a6b658ab54c7e4f3a29e993801704101a949f9bf83',
    ('PurlCarry-v0', 'kinematic'): 'f16ed4f50f3a534c13ded0405d4a9f1770f1d0e819627714ead54f2ea4ec1a68',
    ('PurlCarry-v0', 'wheels'): 'f4921ec90d6dadb996498aaa42388e9006aad6566de8a4b0fecc5d96dd7e3e99',
    ('PurlCarryDense-v0', 'kinematic'): 'f3014f05b0c67c1847ede56596cc083085c9e790533f4711acd73fa59989ccfb',
    ('PurlCarryDense-v0', 'wheels'): '09cb67a7d936f29eed5bb58bcfaa6b62f1616c32f171fdbb53cbfec5a8f6633a',
    ('PurlPickAndPlace-v0', 'kinematic'): 'b8a6a2f2379a3a6d0c0d3733fb02668e2d45dfada9bf06dde934246563910a63',
    ('PurlPickAndPlace-v0', 'wheels'): '855525329820c1706f30acc764f53601c92700bba6111484cc2254da575327ec',
    ('PurlPickAndPlaceDense-v0', 'kinematic'): '6a956648db717199d2418e1224a3d9e9f9b5720277faa6980419d58104409cc7',
    ('PurlPickAndPlaceDense-v0', 'wheels'): '447ea7c718fb11755871cd631a4cd675de3174a587eed11245ff3267dfd9fb98',
    ('PurlNavigate-v0', 'kinematic'): '6d3ee7cc0b29ce53d08a56bb48b1079b9430586620b3d851211348629f90cf5e',
    ('PurlNavigate-v0', 'wheels'): '28cd3a5007e591c5c216af2cb5e8efcbbebbaa2ef2de2ef7d24959c90a6f336f',
    ('PurlNavigateDense-v0', 'kinematic'): 'c655f3cd922831292973ae783aea3a807fc6ca7e5595f37f6b02d06146658b6e',
    ('PurlNavigateDense-v0', 'wheels'): '0287d48ee3c137dc34295b4a65ccfc3b11cffc1ef3e2407863d36347eeff274c',
}

PINNED_WITHOUT_AVX512 = {
    # (id, base_model): the digest where numpy dispatches without AVX-512 (others as PINNED)
    ('PurlNavigate-v0', 'kinematic'): 'ec9d75b5be6c464c7bdd7f37a23d5c0c39edd000dcc9797c252a5873d23668bb',
    ('PurlNavigate-v0', 'wheels'): 'c90c29da526571d296f3b93903bd7aaa540429416dc4b6b2f2f9845879523461',
    ('PurlNavigateDense-v0', 'kinematic'): 'dba11186f6906dd1beda56a664d6ba81fd4b620293ff96cbfa1c6ec49a53c77c',
    ('PurlNavigateDense-v0', 'wheels'): '72c7670d5dee1a4ee4d43a5316f73aa78fad39d8f99be85bfc097bf0e3b779b1',
}


def numpy_has_avx512() -> bool:
    """Whether numpy dispatches its SIMD kernels with AVX-512 (Skylake-X level) here."""
    try:
        from numpy._core._multiarray_umath import __cpu_features__
    except ImportError:  # numpy < 2
        from numpy.core._multiarray_umath import __cpu_features__
    return bool(__cpu_features__.get("AVX512_SKX"))


def pinned_digest(env_id: str, base_model: str) -> str:
    """The pinned rollout digest of ``(env_id, base_model)`` for this machine's numpy."""
    key = (env_id, base_model)
    if not numpy_has_avx512() and key in PINNED_WITHOUT_AVX512:
        return PINNED_WITHOUT_AVX512[key]
    return PINNED[key]


PLANNER_IDS = ("PurlReach-v0", "PurlCarry-v0", "PurlPickAndPlace-v0", "PurlNavigate-v0")
PINNED_PLANNER = {
    # (id, base_model): SHA-256 of the planner policy's actions, episode seed 0
    ('PurlReach-v0', 'kinematic'): '0282bd4019a4fa1ef018e7d4e6e2f1bf8aa1ff4440ee085e0644be49ce134256',
    ('PurlReach-v0', 'wheels'): 'a0b11d37fbe624fb31b6654d1e83f3b02a14e8ff981cd629f8f099b50a5b0c08',
    ('PurlCarry-v0', 'kinematic'): 'b3a0d3c21d36b1c86c2fded89ebff57be8d608666a6e9560a5710c7feb902be6',
    ('PurlCarry-v0', 'wheels'): '8817b744352779611e6889e4c54946e1542af2260ac3ec2dcc4ca72c10a1e484',
    ('PurlPickAndPlace-v0', 'kinematic'): 'bfbb5751b8ba6b70507f9d4582c6cc3885f077a0456320b8667b22018759ec0d',
    ('PurlPickAndPlace-v0', 'wheels'): '34e0b25fca79fe59cbc0a05e7e1c6fed71dff536951afa9b29a93756df837968',
    ('PurlNavigate-v0', 'kinematic'): '2667c1ffd2c280cf587e8980409c57ba4cc5a717e80ad6f90f9f0171aace723f',
    ('PurlNavigate-v0', 'wheels'): '5a78a3b125e355835df001ff249740b8ca2e854478cfcc3e143805ab6b226ec9',
}


def rollout_digest(env_id: str, base_model: str, steps: int = STEPS) -> str:
    """SHA-256 over a seeded random rollout's observations, rewards, flags and infos."""
    env = gym.make(env_id, base_model=base_model)
    digest = hashlib.sha256()

    def add(obs: dict, info: dict, *extra: object) -> None:
        for key in sorted(obs):
            digest.update(np.ascontiguousarray(obs[key]).tobytes())
        digest.update(json.dumps([info, *extra], sort_keys=True).encode())

    rng = np.random.default_rng(0)
    obs, info = env.reset(seed=0)
    add(obs, info)
    for t in range(steps):
        action = rng.uniform(-1.0, 1.0, 9).astype(np.float32)
        obs, reward, terminated, truncated, info = env.step(action)
        add(obs, info, reward, terminated, truncated)
        if terminated or truncated or t == steps // 2:
            obs, info = env.reset(seed=1 + t)
            add(obs, info)
    env.close()
    return digest.hexdigest()


def planner_digest(env_id: str, base_model: str, seed: int = 0) -> str:
    """SHA-256 over the planner policy's actions in one seeded episode."""
    from purl_gym_agents.loading.policies import load_policy

    env = gym.make(env_id, base_model=base_model)
    policy = load_policy("planner", env)
    digest = hashlib.sha256()
    obs, _ = env.reset(seed=seed)
    done = False
    while not done:
        action, _ = policy.predict(obs, deterministic=True)
        digest.update(np.ascontiguousarray(action).tobytes())
        obs, _, terminated, truncated, _ = env.step(action)
        done = terminated or truncated
    env.close()
    return digest.hexdigest()


@pytest.mark.parametrize("base_model", BASE_MODELS)
@pytest.mark.parametrize("env_id", PURL_IDS)
def test_rollout_is_pinned(env_id: str, base_model: str) -> None:
    assert (env_id, base_model) in PINNED, "a new id needs its pinned digest"
    assert rollout_digest(env_id, base_model) == pinned_digest(env_id, base_model)


@pytest.mark.parametrize("base_model", BASE_MODELS)
@pytest.mark.parametrize("env_id", PLANNER_IDS)
def test_planner_actions_are_pinned(env_id: str, base_model: str) -> None:
    assert planner_digest(env_id, base_model) == PINNED_PLANNER[env_id, base_model]


if __name__ == "__main__":
    for env_id in PURL_IDS:
        for base_model in BASE_MODELS:
            print(f"    ({env_id!r}, {base_model!r}): {rollout_digest(env_id, base_model)!r},")
    print()
    for env_id in PLANNER_IDS:
        for base_model in BASE_MODELS:
            print(f"    ({env_id!r}, {base_model!r}): {planner_digest(env_id, base_model)!r},")
