"""The plain install, ``pip install purl-gym``: the environments, the planner policy, the
measures and ``purl-gym demo`` work without any package that only an extra (``[train]``,
``[fast]``, ``[dev]`` ...) brings; here every such package is made unimportable in a fresh
interpreter."""

from __future__ import annotations

import importlib.metadata
import os
import re
import subprocess
import sys
import textwrap

import pytest


def _name(requirement: str) -> str:
    return re.sub(r"[-_.]+", "-", re.match(r"[A-Za-z0-9_.-]+", requirement).group(0)).lower()


def extra_only_modules() -> list[str]:
    """Top-level import names of the installed distributions that only purl-gym's extras
    require (stable_baselines3, torch, jax, ray, minari, yaml ...)."""
    requires = importlib.metadata.requires("purl-gym") or []
    base = {_name(r) for r in requires if "extra ==" not in r}
    extras = {_name(r) for r in requires if "extra ==" in r} - base - {"purl-gym"}
    provided = importlib.metadata.packages_distributions()
    return sorted(module for module, dists in provided.items()
                  if dists and all(_name(d) in extras for d in dists) and module.isidentifier())


SCRIPT = """
import importlib.abc, sys

BLOCKED = set({blocked!r})

class Blocker(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in BLOCKED:
            raise ModuleNotFoundError(f"No module named {{name!r}} (blocked)", name=name)

sys.meta_path.insert(0, Blocker())

import gymnasium as gym
import purl_gym
from purl_gym.cli import main
from purl_gym_agents.loading.policies import load_policy

for env_id in purl_gym.ENV_IDS:
    env = gym.make(env_id)
    obs, info = env.reset(seed=0)
    if env_id.startswith("Purl"):
        action, _ = load_policy("planner", env).predict(obs, deterministic=True)
    else:
        action = env.action_space.sample()
    env.step(action)
    env.close()
main(["reproduce", "wheeled-jack"])
main(["demo", "--out", "demo"])
print("loaded:", sorted(m for m in sys.modules if m.split(".")[0] in BLOCKED))
"""


def test_the_plain_install_needs_no_extra(tmp_path):
    blocked = extra_only_modules()
    assert {"stable_baselines3", "torch", "yaml"} <= set(blocked), blocked
    env = {**os.environ, "OMP_NUM_THREADS": "1", "MPLBACKEND": "Agg"}
    result = subprocess.run([sys.executable, "-c", textwrap.dedent(SCRIPT.format(blocked=blocked))],
                            cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-3000:]
    assert result.stdout.strip().endswith("loaded: []")
    assert (tmp_path / "demo" / "demo_exp1_strip.png").is_file()


def test_the_blocker_blocks():
    script = SCRIPT.split("import gymnasium")[0].format(blocked=["torch"]) + "import torch\n"
    result = subprocess.run([sys.executable, "-c", textwrap.dedent(script)], capture_output=True,
                            text=True, timeout=60)
    assert result.returncode != 0 and "No module named 'torch' (blocked)" in result.stderr


@pytest.mark.parametrize("extra", ["train", "fast", "dev"])
def test_each_profile_is_an_extra(extra):
    requires = importlib.metadata.requires("purl-gym") or []
    assert any(f'extra == "{extra}"' in r for r in requires), extra
