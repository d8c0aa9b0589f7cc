"""Property-based tests (Hypothesis): whatever keyword arguments, reset options or actions a
user passes, an environment either works or raises ``ValueError`` naming what was wrong, at
``gym.make`` or ``reset``; never another exception later."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import purl_gym  # noqa: E402,F401

ANYTHING = st.one_of(
    st.none(), st.booleans(), st.integers(-10, 10), st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=6), st.lists(st.floats(-2, 2), max_size=4),
    st.dictionaries(st.text(max_size=5), st.floats(-1, 1), max_size=2),
    st.tuples(st.floats(-1, 3), st.floats(-1, 3)),
)
KWARGS = ("geometry", "control_type", "base_model", "wheel_control", "reward_type",
          "reward_terms", "friction_range", "mass_scale_range", "wheel_radius_error",
          "observation_noise", "render_width", "render_height", "camera")
SETTINGS = settings(max_examples=60, deadline=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture])


@pytest.fixture(scope="module")
def env():
    made = gym.make("PurlReach-v0")
    yield made
    made.close()


@SETTINGS
@given(name=st.sampled_from(KWARGS), value=ANYTHING)
def test_a_keyword_argument_works_or_is_refused_by_name(name, value):
    try:
        made = gym.make("PurlReach-v0", **{name: value})
    except ValueError as exc:
        assert name.split("_")[0] in str(exc) or name in str(exc), (name, value, str(exc))
        return
    try:
        made.reset(seed=0)
        made.step(made.action_space.sample())
    finally:
        made.close()


@SETTINGS
@given(options=st.one_of(ANYTHING, st.dictionaries(st.sampled_from(["scenario", "x"]),
                                                    ANYTHING, max_size=2)))
def test_reset_options_work_or_are_refused_by_name(env, options):
    try:
        env.reset(seed=0, options=options)
    except ValueError as exc:
        assert "option" in str(exc) or "scenario" in str(exc), (options, str(exc))


@SETTINGS
@given(action=st.one_of(
    st.lists(st.floats(allow_nan=True, allow_infinity=True, width=32), min_size=0, max_size=12),
    st.lists(st.floats(-1e6, 1e6, width=32), min_size=9, max_size=9)))
def test_an_action_steps_or_is_refused(env, action):
    env.reset(seed=0)
    a = np.asarray(action, dtype=np.float32)
    valid = a.shape == (9,) and np.all(np.isfinite(a))
    if not valid:
        with pytest.raises(ValueError):
            env.step(a)
        return
    obs, reward, *_ = env.step(a)
    assert np.isfinite(reward)
    assert env.observation_space.contains(obs)


@SETTINGS
@given(horizon=ANYTHING)
def test_mk_horizon_is_bounded(horizon):
    from purl_gym.envs.mk_motion_pattern import MAX_HORIZON

    try:
        gym.make("MKMotionPattern-v0", horizon=horizon)
    except ValueError as exc:
        assert "horizon" in str(exc)
        return
    assert 0 < horizon <= MAX_HORIZON
