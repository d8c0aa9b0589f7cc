"""Models saved before the learning modules moved (purl-gym 0.1.0's flat module paths) load
and act as they did."""

from __future__ import annotations

import base64
import json
import sys
import zipfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import purl_gym  # noqa: F401
from purl_gym_agents.learning import features
from purl_gym_agents.learning.registry import ALGORITHMS
from purl_gym_agents.learning.saved_paths import RENAMED, load_saved
from purl_gym_agents.loading.pretrained import pretrained_model

OLD = "purl_gym_agents.features"


def _saved_by_0_1(model: Path, out: Path) -> Path:
    """A copy of ``model`` whose pickled ``policy_kwargs`` name its extractor at purl-gym
    0.1.0's module path, ``purl_gym_agents.features.<class>`` (pickled for real, with the
    class standing at its old path while it is pickled)."""
    import cloudpickle

    with zipfile.ZipFile(model) as archive:
        members = {name: archive.read(name) for name in archive.namelist()}
    data = json.loads(members["data"])
    kwargs = cloudpickle.loads(base64.b64decode(data["policy_kwargs"][":serialized:"]))
    cls = kwargs["features_extractor_class"]
    assert getattr(features, cls.__name__) is cls
    sys.modules[OLD], cls.__module__ = features, OLD
    try:
        blob = cloudpickle.dumps(kwargs)
    finally:
        del sys.modules[OLD]
        cls.__module__ = features.__name__
    data["policy_kwargs"][":serialized:"] = base64.b64encode(blob).decode()
    members["data"] = json.dumps(data).encode()
    with zipfile.ZipFile(out, "w") as archive:
        for name, payload in members.items():
            archive.writestr(name, payload)
    return out


def test_every_old_path_names_a_current_module():
    for old, new in RENAMED.items():
        assert old.count(".") == 1 and new.startswith("purl_gym_agents.learning.")
        assert new.rsplit(".", 1)[1] == old.rsplit(".", 1)[1]


def test_a_model_naming_the_old_paths_acts_as_the_shipped_one(tmp_path):
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import SAC

    shipped = pretrained_model("PurlReach-v0")
    old = _saved_by_0_1(shipped, tmp_path / "old.zip")
    with pytest.raises(ModuleNotFoundError, match=OLD):
        SAC.load(str(old), device="cpu")  # a plain load cannot find the old path
    env = gym.make("PurlReach-v0")
    now = ALGORITHMS["sac"].load(shipped, env)
    before = ALGORITHMS["sac"].load(old, env)  # through load_saved
    assert OLD not in sys.modules  # the old name does not outlive the load
    obs, _ = env.reset(seed=3)
    for _ in range(5):
        np.testing.assert_array_equal(now.predict(obs, deterministic=True)[0],
                                      before.predict(obs, deterministic=True)[0])
        obs, *_ = env.step(env.action_space.sample())
    env.close()


def test_other_missing_modules_still_fail():
    def load():
        import purl_gym_agents.no_such_module  # noqa: F401

    with pytest.raises(ModuleNotFoundError, match="no_such_module"):
        load_saved(load)
