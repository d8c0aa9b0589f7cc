"""Behaviour cloning and DAgger from the planner (purl_gym_agents.learning.imitation, .dagger)."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest
import torch
from recording import Recording

import purl_gym  # noqa: F401  (registers the ids)
from purl_gym.cli import main
from purl_gym_agents.experiments.curves import load_curve
from purl_gym_agents.learning.checkpoint import read_checkpoint
from purl_gym_agents.learning.dagger import check_imitation_arguments
from purl_gym_agents.learning.hyperparams import load_hyperparams
from purl_gym_agents.learning.imitation import (
    Demonstrations,
    action_error,
    fit_actor,
    label_episodes,
    mean_action_error,
)
from purl_gym_agents.loading.policies import load_policy
from purl_gym_agents.policies.planner import PlannerPolicy

KW = {"base_model": "kinematic", "control_type": "twist"}


def make_reach() -> gym.Env:
    return gym.make("PurlReach-v0", **KW)


@pytest.fixture(scope="module")
def reach_demos() -> Demonstrations:
    env = make_reach()
    expert = PlannerPolicy(env.unwrapped)
    data, records = label_episodes(expert, expert, make_reach, 6, 100)
    env.close()
    assert all(r.success for r in records)
    return data


def test_the_labeller_labels_every_state_the_actor_meets_but_the_last() -> None:
    env = make_reach()
    actor = Recording(PlannerPolicy(env.unwrapped))
    data, records = label_episodes(actor, PlannerPolicy(env.unwrapped), make_reach, 2, 7)
    env.close()
    # the same planner in shadow labels exactly what the acting planner did
    assert len(data) == sum(r.steps for r in records)
    np.testing.assert_array_equal(data.actions, np.stack(actor.actions))


def test_labels_of_a_random_actor_are_the_experts_actions_at_its_states() -> None:
    env = make_reach()
    actor = load_policy("random", env, seed=3)
    data, _ = label_episodes(actor, PlannerPolicy(env.unwrapped), make_reach, 1, 11)
    again, _ = label_episodes(actor, PlannerPolicy(env.unwrapped), make_reach, 1, 11)
    env.close()
    np.testing.assert_array_equal(data.actions, again.actions)  # seeded: reproducible
    assert not np.allclose(data.actions, data.actions.mean(0))  # and not a constant


def test_demonstrations_merge_and_subset(reach_demos: Demonstrations) -> None:
    both = Demonstrations()
    both.merge(reach_demos)
    both.merge(reach_demos.subset(np.arange(5)))
    assert len(both) == len(reach_demos) + 5
    for key, value in both.observations.items():
        np.testing.assert_array_equal(value[-5:], reach_demos.observations[key][:5])
    np.testing.assert_array_equal(both.actions[-5:], reach_demos.actions[:5])


def test_behaviour_cloning_beats_predicting_the_mean_on_held_out_steps(
        reach_demos: Demonstrations) -> None:
    from stable_baselines3 import SAC

    from purl_gym_agents.learning.features import EgocentricGoalExtractor

    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    order = rng.permutation(len(reach_demos))
    held_out, train = reach_demos.subset(order[:100]), reach_demos.subset(order[100:])
    env = make_reach()
    model = SAC("MultiInputPolicy", env, buffer_size=1, seed=0, device="cpu",
                policy_kwargs={"features_extractor_class": EgocentricGoalExtractor,
                               "net_arch": [128, 128]})
    env.close()
    actor = model.policy.actor
    before = action_error(actor, held_out)
    optimizer = torch.optim.Adam(actor.parameters(), lr=1e-3)
    fit_actor(actor, optimizer, train, epochs=40, batch_size=64, rng=rng)
    baseline = mean_action_error(train, held_out)
    after = action_error(actor, held_out)
    assert after < 0.25 * baseline < before, (after, baseline, before)


def test_bc_hyperparameters_are_checked() -> None:
    params = load_hyperparams("PurlCarry-v0", "bc")
    check_imitation_arguments(params)
    with pytest.raises(ValueError, match="unknown bc hyperparameters"):
        check_imitation_arguments({**params, "gamma": 0.9})
    with pytest.raises(ValueError, match="dagger_rounds"):
        check_imitation_arguments({**params, "dagger_rounds": -1})
    with pytest.raises(ValueError, match="learning_rate"):
        check_imitation_arguments({**params, "learning_rate": "fast"})


EXTRACTOR = "importlib.import_module('purl_gym_agents.learning.features').StandardisedEgocentricExtractor"
TINY = f"""PurlReach-v0:
  demonstrations: 2
  dagger_rounds: 1
  dagger_episodes: 1
  epochs: 2
  batch_size: 64
  learning_rate: !!float 1e-3
  policy_kwargs: "dict(features_extractor_class={EXTRACTOR}, net_arch=[32, 32])"
  env_kwargs: {{base_model: kinematic, control_type: twist}}
"""


def train_tiny(tmp_path, capsys, env_id: str, section: str) -> tuple:
    """Train ``--algo bc`` on ``section`` (a bc.yml text); the run directory and its result."""
    (tmp_path / "bc.yml").write_text(section)
    out = tmp_path / "run"
    assert main(["train", "--env", env_id, "--algo", "bc", "--hyperparams",
                 str(tmp_path / "bc.yml"), "--eval-episodes", "1", "--out", str(out),
                 "--json"]) == 0
    return out, json.loads(capsys.readouterr().out.strip().splitlines()[-1])


def test_train_bc_end_to_end_and_the_model_loads_like_any_other(tmp_path, capsys) -> None:
    out, result = train_tiny(tmp_path, capsys, "PurlReach-v0", TINY)
    assert result["algo"] == "bc" and result["timesteps"] > 0
    curve = load_curve(out)  # one evaluation after round 0 and one after the DAgger round
    assert len(curve.timesteps) == 2 and curve.timesteps[1] > curve.timesteps[0]
    for spec in (f"bc:{out / 'model.zip'}", f"model:{out / 'model.zip'}"):
        assert main(["evaluate", "--model", spec, "--env", "PurlReach-v0", "--episodes", "1",
                     "--json"]) == 0
        report = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
        assert report["control_type"] == "twist"


def make_navigate() -> gym.Env:
    return gym.make("PurlNavigate-v0", **KW)


class SeenStates(Recording):
    """A recording policy that also keeps the observations it acted on."""

    def __init__(self, policy) -> None:
        super().__init__(policy)
        self.observations = []

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        self.observations.append({k: np.array(v) for k, v in obs.items()})
        return super().predict(obs, state, episode_start, deterministic)


def test_dagger_labels_are_the_feedback_planners_actions_at_the_learners_states() -> None:
    from purl_gym_agents.policies.feedback import FeedbackPlannerPolicy

    env = make_navigate()
    learner = SeenStates(load_policy("random", env, seed=5))
    expert = FeedbackPlannerPolicy(env.unwrapped)
    data, records = label_episodes(learner, expert, make_navigate, 2, 21)
    # every state the learner acted on, in order, and nothing else
    assert len(data) == len(learner.observations) == sum(r.steps for r in records)
    for key in data.observations:
        np.testing.assert_array_equal(data.observations[key],
                                      np.stack([o[key] for o in learner.observations]))
    assert data.starts.tolist() == [i in (0, records[0].steps) for i in range(len(data))]
    # each label is what a fresh expert answers at that state, not what the learner did
    fresh = FeedbackPlannerPolicy(env.unwrapped)
    env.close()
    labels = np.stack([fresh.predict(o)[0] for o in learner.observations])
    np.testing.assert_array_equal(data.actions, labels)
    assert not np.allclose(data.actions, np.stack(learner.actions))


def test_the_mixture_acts_as_the_expert_with_probability_beta_and_labels_stay_the_experts():
    from purl_gym_agents.policies.feedback import FeedbackPlannerPolicy

    taken = []

    class Taken(gym.Wrapper):
        def step(self, action):
            taken.append(np.array(action))
            return self.env.step(action)

    env = make_navigate()
    expert = FeedbackPlannerPolicy(env.unwrapped)
    learner = SeenStates(load_policy("random", env, seed=5))
    data, records = label_episodes(learner, expert, lambda: Taken(make_navigate()), 2, 21,
                                   beta=0.5)
    fresh = FeedbackPlannerPolicy(env.unwrapped)
    env.close()
    # the learner was asked at every state; the labels are the expert's there
    assert len(data) == len(learner.observations) == len(taken) == sum(r.steps for r in records)
    np.testing.assert_array_equal(data.actions,
                                  np.stack([fresh.predict(o)[0] for o in learner.observations]))
    # each action taken is the expert's label where the seeded draw (one a step, across the
    # episodes) says so, the learner's elsewhere
    expert_acts = np.random.default_rng(21).random(len(data)) < 0.5
    want = np.where(expert_acts[:, None], data.actions, np.stack(learner.actions))
    np.testing.assert_array_equal(np.stack(taken), want)
    assert 0.3 < expert_acts.mean() < 0.7 and not np.array_equal(want, np.stack(learner.actions))


def test_a_mixture_of_beta_one_is_the_expert_and_of_beta_zero_the_learner() -> None:
    from purl_gym_agents.learning.imitation import ExpertLabeller, ExpertMixture
    from purl_gym_agents.policies.feedback import FeedbackPlannerPolicy

    env = make_navigate()
    obs, _ = env.reset(seed=3)
    expert = FeedbackPlannerPolicy(env.unwrapped)
    labeller = ExpertLabeller(expert)
    labeller.reset(obs)
    rng = np.random.default_rng(0)
    mixed = [ExpertMixture(load_policy("random", env, seed=5), labeller, beta, rng)
             .predict(obs)[0] for beta in (1.0, 0.0)]
    want = [expert.predict(obs)[0], load_policy("random", env, seed=5).predict(obs)[0]]
    env.close()
    assert all(np.array_equal(a, b) for a, b in zip(mixed, want, strict=True))
    assert not np.array_equal(*want)


def test_windows_stay_inside_their_episode() -> None:
    from purl_gym_agents.learning.action_chunks import windows

    starts = np.array([1, 0, 0, 1, 0], bool)  # episodes: rows 0-2 and 3-4
    data = Demonstrations({"x": np.zeros((5, 1), np.float32)}, np.zeros((5, 2), np.float32),
                          starts)
    inputs, targets, mask = windows(data, history=3, chunk=2)
    assert inputs.tolist() == [[0, 0, 0], [0, 0, 1], [0, 1, 2], [3, 3, 3], [3, 3, 4]]
    assert mask.tolist() == [[True, True], [True, True], [True, False], [True, True],
                             [True, False]]
    assert targets[mask].tolist() == [0, 1, 1, 2, 2, 3, 4, 4]


def test_bc_recipe_keys_are_checked() -> None:
    params = load_hyperparams("PurlNavigate-v0", "bc")
    for key, bad, message in (("expert", "oracle", "expert must be one of"),
                              ("loss", "l3", "loss must be one of"),
                              ("history", 5, r"history must be an integer in \[1, 4\]"),
                              ("chunk", 0, "chunk must be"),
                              ("near_goal_weight", -1, "near_goal_weight must be"),
                              ("dagger_beta", 1.0, r"dagger_beta must be a number in \[0, 1\)"),
                              ("dagger_beta", True, "dagger_beta must be"),
                              ("rate_twins", 5, r"rate_twins must be an integer in \[0, 4\]"),
                              ("rate_twins", 1.0, "rate_twins must be")):
        with pytest.raises(ValueError, match=message):
            check_imitation_arguments({**params, key: bad})


def test_rate_twins_need_a_memoryless_expert_and_form() -> None:
    params = load_hyperparams("PurlNavigate-v0", "bc")
    check_imitation_arguments({**params, "rate_twins": 2})
    for key, value in (("expert", "planner"), ("history", 2), ("chunk", 3)):
        with pytest.raises(ValueError, match="rate_twins needs expert feedback-planner"):
            check_imitation_arguments({**params, "rate_twins": 1, key: value})


def test_a_rate_twin_is_its_step_with_another_steps_rates_and_the_experts_label() -> None:
    from purl_gym_agents.learning.imitation import RATE_FIELDS, rate_twins
    from purl_gym_agents.policies.feedback import FeedbackPlannerPolicy

    env = make_navigate()
    expert = FeedbackPlannerPolicy(env.unwrapped)
    data, _ = label_episodes(load_policy("random", env, seed=5), expert, make_navigate, 1, 21)
    data = data.subset(np.arange(0, len(data), 10))  # 25 steps
    twins = rate_twins(data, expert, 2, np.random.default_rng(4))
    again = rate_twins(data, expert, 2, np.random.default_rng(4))
    n, rates = len(data), np.r_[tuple(RATE_FIELDS)]
    assert len(twins) == 2 * n and twins.starts.all()
    np.testing.assert_array_equal(twins.actions, again.actions)
    rng = np.random.default_rng(4)
    observed = data.observations["observation"]
    for j in range(2):
        rows = slice(j * n, (j + 1) * n)
        twin = {k: v[rows] for k, v in twins.observations.items()}
        source = rng.permutation(n)
        # the rates are the source step's, everything else the step's own
        np.testing.assert_array_equal(twin["observation"][:, rates], observed[source][:, rates])
        rest = np.setdiff1d(np.arange(observed.shape[1]), rates)
        np.testing.assert_array_equal(twin["observation"][:, rest], observed[:, rest])
        for key in ("achieved_goal", "desired_goal"):
            np.testing.assert_array_equal(twin[key], data.observations[key])
        # each label is what a fresh expert answers at the twin's observation
        fresh = FeedbackPlannerPolicy(env.unwrapped)
        labels = [fresh.predict({k: v[i] for k, v in twin.items()})[0] for i in range(n)]
        np.testing.assert_array_equal(twins.actions[rows], np.stack(labels))
    env.close()
    # the rates were moved: most twins carry rates other than their step's
    moved = (twins.observations["observation"][:n, rates] != observed[:, rates]).any(axis=1)
    assert moved.mean() > 0.8


def test_dagger_with_rate_twins_fits_on_the_twins_too(tmp_path, capsys) -> None:
    section = TINY_FEEDBACK.replace("  history: 2\n  chunk: 3\n", "  rate_twins: 1\n")
    out, result = train_tiny(tmp_path, capsys, "PurlNavigate-v0", section)
    assert result["timesteps"] == 500  # the twins are labelled, not stepped
    state = read_checkpoint(out)
    assert len(state["data"]) == 2 * 500  # every labelled step and its twin


TINY_FEEDBACK = (TINY.replace("PurlReach-v0:", "PurlNavigate-v0:\n  expert: feedback-planner\n"
                              "  loss: huber\n  history: 2\n  chunk: 3\n  near_goal_weight: 2.0")
                 .replace("demonstrations: 2", "demonstrations: 1").replace("epochs: 2", "epochs: 1")
                 .replace("StandardisedEgocentricExtractor", "RobotFrameExtractor"))


def test_dagger_from_the_feedback_planner_with_history_and_chunks_end_to_end(tmp_path,
                                                                               capsys) -> None:
    out, result = train_tiny(tmp_path, capsys, "PurlNavigate-v0", TINY_FEEDBACK)
    assert result["timesteps"] == 500  # one expert and one learner episode of 250 steps
    assert result["model_path"] == str(out / "model.pt")
    saved = torch.load(out / "model.pt")
    assert (saved["history"], saved["chunk"]) == (2, 3)
    assert len(load_curve(out).timesteps) == 2
    for spec in (f"bc:{out / 'model.pt'}", f"model:{out / 'model.pt'}"):
        assert main(["evaluate", "--model", spec, "--env", "PurlNavigate-v0", "--episodes", "1",
                     "--json"]) == 0
        json.loads(capsys.readouterr().out.strip().splitlines()[-1])


def test_fine_tuning_starts_from_the_clones_actions_and_standardisation(reach_demos) -> None:
    from stable_baselines3 import SAC

    from purl_gym_agents.learning.features import RobotFrameExtractor
    from purl_gym_agents.learning.finetune import _start_from

    env = make_reach()
    kwargs = {"features_extractor_class": RobotFrameExtractor, "net_arch": [16]}
    clone, tuned = (SAC("MultiInputPolicy", env, buffer_size=1, seed=s, device="cpu",
                        policy_kwargs=kwargs) for s in (0, 1))
    env.close()
    clone.policy.actor.features_extractor.standardise(reach_demos.tensors())
    _start_from(tuned, clone, std=0.1)
    obs = reach_demos.tensors(np.arange(20))
    with torch.no_grad():
        np.testing.assert_array_equal(tuned.policy.actor(obs, deterministic=True),
                                      clone.policy.actor(obs, deterministic=True))
        _, log_std, _ = tuned.policy.actor.get_action_dist_params(obs)
        critic_features = tuned.policy.critic.features_extractor(obs)
    np.testing.assert_allclose(log_std, np.log(0.1), rtol=1e-6)
    np.testing.assert_array_equal(critic_features, clone.policy.actor.features_extractor(obs))


def test_fine_tuning_keys_are_checked() -> None:
    params = load_hyperparams("PurlNavigate-v0", "bc")
    for extra, message in (({"finetune_steps": 10, "finetune_algo": "ppo"}, "finetune_algo"),
                           ({"finetune_steps": 10, "finetune_algo": "sac", "chunk": 2},
                            "memoryless clone"),
                           ({"finetune_std": 0.0}, "finetune_std"),
                           ({"finetune_warmup": -1}, "finetune_warmup")):
        with pytest.raises(ValueError, match=message):
            check_imitation_arguments({**params, **extra})


@pytest.mark.slow
def test_dagger_then_fine_tuning_end_to_end(tmp_path, capsys) -> None:
    section = TINY_FEEDBACK.replace("  history: 2\n  chunk: 3\n", "") + (
        "  finetune_steps: 300\n  finetune_algo: sac\n  finetune_warmup: 100\n"
        "  finetune_demos: 1\n")
    out, result = train_tiny(tmp_path, capsys, "PurlNavigate-v0", section)
    # 250 expert + 250 learner steps, 300 fine-tuning steps, one expert episode in its buffer
    assert result["timesteps"] == 1050 and result["model_path"] == str(out / "model.zip")
    assert len(load_curve(out).timesteps) == 2 + 1 + 5
    assert main(["evaluate", "--model", f"model:{out / 'model.zip'}", "--env", "PurlNavigate-v0",
                 "--episodes", "1", "--json"]) == 0


class CountingChunks(torch.nn.Module):
    """A stand-in ChunkedActor: call k predicts ``10 k + j`` for the j-th step ahead."""

    history, chunk = 2, 3

    def __init__(self) -> None:
        super().__init__()
        self.calls, self.frames = 0, []

    def forward(self, frames):
        self.frames.append(frames["x"][0, :, 0].tolist())
        out = 10.0 * self.calls + torch.arange(self.chunk, dtype=torch.float32)
        self.calls += 1
        return out.reshape(1, self.chunk, 1)


def test_temporal_ensembling_weights_every_chunks_prediction_for_the_step_oldest_first() -> None:
    from purl_gym_agents.learning.action_chunks import ChunkedPolicy

    decay = 0.5
    policy, state, got = ChunkedPolicy(CountingChunks(), decay), None, []
    for t in range(5):
        action, state = policy.predict({"x": np.array([float(t)])}, state,
                                       episode_start=np.array([t == 0]))
        got.append(float(action[0]))
    for t, value in enumerate(got):
        made = list(range(max(0, t - 2), t + 1))  # the chunks that cover step t, oldest first
        w = np.exp(-decay * np.arange(len(made)))
        want = sum(wi * (10 * k + (t - k)) for wi, k in zip(w, made, strict=True)) / w.sum()
        assert value == pytest.approx(want), t
    # the history: the first observation repeated before the episode, then a sliding window
    assert policy.actor.frames == [[0, 0], [0, 1], [1, 2], [2, 3], [3, 4]]
    policy.predict({"x": np.array([9.0])}, state, episode_start=np.array([True]))
    assert policy.actor.frames[-1] == [9, 9]


def test_a_recipe_name_tells_the_measured_recipes_apart() -> None:
    from purl_gym_agents.learning.imitation_forms import RECIPE_DEFAULTS, recipe_name

    params = {**RECIPE_DEFAULTS, **load_hyperparams("PurlNavigate-v0", "bc")}
    assert recipe_name(params) == ", feedback-planner, RobotFrameExtractor, l1"
    assert recipe_name({**params, "chunk": 4, "finetune_steps": 5000, "finetune_algo": "sac"}) \
        == ", feedback-planner, RobotFrameExtractor, l1, chunk 4, +5000 sac steps"
    wide = {**params, "policy_kwargs": {**params["policy_kwargs"], "net_arch": [512, 512, 512]}}
    assert recipe_name(wide) == ", feedback-planner, RobotFrameExtractor, l1, net 512x512x512"
    assert recipe_name({**params, "dagger_beta": 0.5}) \
        == ", feedback-planner, RobotFrameExtractor, l1, beta 0.5^i"
    assert recipe_name({"demonstrations": 20}) == ""  # a section written before the keys


def test_the_stall_report_finds_a_learner_that_stands_and_asks_its_expert_there(
        example) -> None:
    """examples/clone_stalls.py: a learner that never moves stalls once, at the 25th step,
    and the label it reports is the feedback planner's at that step's observation."""
    from purl_gym_agents.policies.feedback.policy import FeedbackPlannerPolicy

    stall_report = example("clone_stalls")

    class Standing:
        def predict(self, obs, deterministic=True):
            return np.zeros(env.action_space.shape, np.float32), None

    env = gym.make("PurlCarry-v0", control_type="twist")
    stalls, success = stall_report.episode_stalls(Standing(), env, seed=0)
    assert not success
    (stall,) = stalls  # one stall: the platform never moves again, and it is reported once
    assert (stall.seed, stall.step) == (0, stall_report.STILL_STEPS - 1)
    assert stall.moved_twists.shape == (len(stall_report.TARGET_MOVES), 2)
    obs, _ = env.reset(seed=0)
    for _ in range(stall.step):
        obs, *_ = env.step(np.zeros(env.action_space.shape, np.float32))
    np.testing.assert_array_equal(stall.label, FeedbackPlannerPolicy(env.unwrapped).predict(obs)[0])
    assert np.any(stall.label != 0)  # the expert would move where the learner stands
    np.testing.assert_array_equal(stall.probed_twists, np.zeros((2, 2)))

    class Copycat:  # turns as it observes the platform turn (a tenth of it: it stands)
        def predict(self, obs, deterministic=True):
            action = np.zeros(env.action_space.shape, np.float32)
            action[1] = 0.1 * obs["observation"][stall_report._YAW_RATE]
            return action, None

    (stall,) = stall_report.episode_stalls(Copycat(), env, seed=0)[0]
    np.testing.assert_allclose(stall.probed_twists, [[0.0, -0.1], [0.0, 0.1]], rtol=1e-6)
    env.close()
