"""The reward sum (``GoalReward``, what ``compute_reward`` returns) on hand-built goals and
``info``: each term's sign and weight, the info keys of repeated terms, the goals a custom term
receives, and the one-line refusals that name the argument and its limit."""

from __future__ import annotations

import numpy as np
import pytest

from purl_gym.envs.reward import GoalReward
from purl_gym.parameters import get_parameters
from purl_gym.rewards import GoalDistance, RewardTerm, Success, as_values, info_values
from purl_gym.tasks.reach import ReachTask

TASK = ReachTask(get_parameters())
GOAL = np.array([1.0, 0.5, 0.8])
AWAY = GOAL + np.array([0.3, 0.4, 0.0])
"""0.5 m from :data:`GOAL`: not a success."""


def test_step_terms_are_their_info_values_negated_and_weighted():
    reward = GoalReward(TASK, [("action_cost", 2.0), ("collision", 0.5)])
    infos = [{"action_cost": 0.25, "collision": 1.0}, {"action_cost": 0.0, "collision": 0.0},
             {"action_cost": 0.5, "collision": True}]
    expected = [-2.0 * 0.25 - 0.5, 0.0, -2.0 * 0.5 - 0.5]
    np.testing.assert_array_equal(reward(np.array([AWAY] * 3), np.array([GOAL] * 3), infos), expected)
    assert [reward(AWAY, GOAL, i) for i in infos] == expected


def test_repeated_term_names_become_numbered_info_keys_and_each_counts():
    reward = GoalReward(TASK, [("goal_distance", 1.0), ("goal_distance", 0.5), ("goal_distance", 0.25)])
    assert reward.names == ["goal_distance", "goal_distance#2", "goal_distance#3"]
    values, _ = reward.terms_and_evaluation(AWAY, GOAL, {})
    assert values == pytest.approx({"goal_distance": -0.5, "goal_distance#2": -0.25,
                                    "goal_distance#3": -0.125}, abs=1e-12)
    assert reward(AWAY, GOAL, {}) == pytest.approx(-0.875, abs=1e-12)


class _AlongX(RewardTerm):
    """A user-defined term that reads the goals themselves: ``-(achieved x - desired x)``."""

    name = "along_x"

    def reward(self, achieved_goal, desired_goal, info, evaluation):
        return -(np.asarray(achieved_goal)[..., 0] - np.asarray(desired_goal)[..., 0])


def test_a_custom_term_receives_the_goals_compute_reward_was_given():
    reward = GoalReward(TASK, [_AlongX(2.0)])
    assert reward(AWAY, GOAL, {}) == pytest.approx(-0.6, abs=1e-12)
    np.testing.assert_allclose(reward(np.array([AWAY, GOAL]), np.array([GOAL, AWAY]), [{}, {}]),
                               [-0.6, 0.6], rtol=0, atol=1e-12)


def test_a_term_made_without_a_weight_counts_once():
    reward = GoalReward(TASK, [Success(), GoalDistance()])
    assert reward(AWAY, GOAL, {}) == pytest.approx(-1.0 - 0.5, abs=1e-12)
    assert reward(GOAL, GOAL, {}) == 0.0
    assert repr(GoalDistance(0.5)) == "GoalDistance(weight=0.5)"


@pytest.mark.parametrize(("achieved", "desired", "message"), [
    (GOAL[:2], GOAL, r"^achieved_goal must have shape \(\.\.\., 3\), got shape \(2,\)$"),
    (GOAL, np.append(GOAL, 0.0), r"^desired_goal must have shape \(\.\.\., 3\), got shape \(4,\)$"),
    (GOAL, np.array([60.0, 0.0, 0.0]),
     r"^desired_goal entry 0 must be in \[-50, 50\] \(the goal space\), got 60\.0$"),
    (np.array([0.0, np.nan, 0.0]), GOAL, r"^achieved_goal must be finite"),
])
def test_bad_goals_are_refused_naming_the_goal_and_the_limit(achieved, desired, message):
    with pytest.raises(ValueError, match=message):
        GoalReward(TASK, [("success", 1.0)])(achieved, desired, {})


def test_a_missing_info_key_names_the_key_and_the_remedy():
    with pytest.raises(KeyError) as caught:
        GoalReward(TASK, [("action_cost", 1.0)])(GOAL, GOAL, {})
    message = caught.value.args[0]
    assert message.startswith("info has no 'action_cost': the reward term that reads it was not "
                              "measured in step(); pass the same reward_terms to the env that "
                              "produced info. compute_reward needs the info dicts")
    assert "HerReplayBuffer pass replay_buffer_kwargs={'copy_info_dict': True}" in message


def test_a_weight_past_its_limit_is_refused_with_the_limit_and_the_reason():
    with pytest.raises(ValueError, match=r"^reward-term weight of 'success' must be a finite number in "
                                         r"\[-1e\+06, 1e\+06\] \(rewards stay resolvable in float32\)"):
        Success(1e7)


def test_info_and_term_values_are_floats_whatever_type_they_come_in():
    assert as_values(np.array([True, False])).dtype == np.float64
    assert as_values(np.arange(2)).dtype == np.float64
    batch = info_values([{"collision": True}, {"collision": False}], "collision")
    assert batch.dtype == np.float64 and batch.tolist() == [1.0, 0.0]
