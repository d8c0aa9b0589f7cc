"""The numbers users read their results from: ``summarize``, the benchmark's outputs and
``purl-gym evaluate``'s summary, on heterogeneous episode records against sums written out
by hand, and the 95 % Wilson interval against published values.

The records differ in every field, the first episode included (so a mean that skips it is
wrong), and success at the end differs from success at some step (so the two rates cannot
stand in for each other).
"""

from __future__ import annotations

import csv
import json
import os
from typing import ClassVar

import pytest

from purl_gym_agents.common.rollout import EpisodeRecord, summarize
from purl_gym_agents.experiments.benchmark import Cell, write_outputs


def _record(episode, success, success_once, steps, steps_to_success, final_distance, path,
            joint, energy, compute, failure) -> EpisodeRecord:
    return EpisodeRecord(episode=episode, seed=100 + episode, success=success,
                         success_once=success_once, steps=steps, steps_to_success=steps_to_success,
                         final_distance=final_distance, path_length=path,
                         joint_displacement_cost=joint, energy=energy,
                         compute_time_per_action=compute, episode_return=-float(steps),
                         physics_failure=failure)


RECORDS = [
    # episode, success, once, steps, to success, final m, path m, joint, energy, compute s, failure
    _record(0, True, True, 40, 12, 0.02, 1.5, 0.3, 2.0, 0.001, False),
    _record(1, False, True, 150, 30, 0.30, 2.5, 0.5, 4.0, 0.003, False),
    _record(2, False, False, 150, None, 1.20, 0.5, 0.1, 1.0, 0.002, True),
    _record(3, True, True, 60, 45, 0.04, 3.0, 0.9, 3.0, 0.004, False),
    _record(4, False, False, 20, None, 2.44, 0.0, 0.2, 0.5, 0.005, False),
]
SUMMARY = {  # by hand from the rows above
    "episodes": 5,
    "success_rate": 2 / 5,
    "success_ci95": [0.1176, 0.7693],  # Wilson at 2 / 5, checked below against the literature
    "success_once_rate": 3 / 5,
    "final_distance": (0.02 + 0.30 + 1.20 + 0.04 + 2.44) / 5,  # 0.8
    "steps_to_success": (12 + 30 + 45) / 3,  # over the episodes that reached it: 29
    "path_length": (1.5 + 2.5 + 0.5 + 3.0 + 0.0) / 5,  # 1.5
    "joint_displacement_cost": (0.3 + 0.5 + 0.1 + 0.9 + 0.2) / 5,  # 0.4
    "energy": (2.0 + 4.0 + 1.0 + 3.0 + 0.5) / 5,  # 2.1
    "compute_time_per_action_ms": 1e3 * (0.001 + 0.003 + 0.002 + 0.004 + 0.005) / 5,  # 3 ms
    "physics_failures": 1,  # 2 successes, 3 successes once, 1 failure: no count stands in
}
OTHER = [  # a second cell: every episode fails, none ever reaches the goal
    _record(0, False, False, 150, None, 0.9, 2.0, 1.0, 6.0, 0.010, False),
    _record(1, False, False, 150, None, 0.7, 4.0, 3.0, 2.0, 0.030, False),
]
OTHER_SUMMARY = {"episodes": 2, "success_rate": 0.0, "success_ci95": [0.0, 0.6576],
                 "success_once_rate": 0.0, "final_distance": 0.8, "steps_to_success": None,
                 "path_length": 3.0, "joint_displacement_cost": 2.0, "energy": 4.0,
                 "compute_time_per_action_ms": 20.0, "physics_failures": 0}


def _assert_summary(summary: dict, expected: dict) -> None:
    assert set(summary) == set(expected)
    for key, value in expected.items():
        if key == "success_ci95":
            assert summary[key] == pytest.approx(value, abs=5e-5), key  # 4 printed digits
        elif value is None or isinstance(value, int):
            assert summary[key] == value and type(summary[key]) is type(value), key
        else:
            assert summary[key] == pytest.approx(value, rel=1e-12), key


def test_summarize_every_field_against_the_hand_sums():
    _assert_summary(summarize(RECORDS), SUMMARY)
    _assert_summary(summarize(OTHER), OTHER_SUMMARY)


def test_summarize_does_not_depend_on_the_episode_order():
    _assert_summary(summarize(RECORDS[::-1]), SUMMARY)


def test_summarize_refuses_no_episodes():
    with pytest.raises(ValueError, match=r"^no episodes to summarise$"):
        summarize([])


# ---------------------------------------------------------------------- Wilson interval
NEWCOMBE = [
    # (k, n, lower, upper): Wilson score intervals of Newcombe, Stat. Med. 17 (1998) 857-872,
    # Table II, method 3 (its 0 / 20 is the first row of HAND), and mirror images k -> n - k.
    (1, 29, 0.0061, 0.1718), (15, 148, 0.0624, 0.1605), (81, 263, 0.2553, 0.3662),
    (28, 29, 0.8282, 0.9939),
]
HAND = [  # (k, n, lower, upper) at k = 0, 1, n - 1, n with n = 20, from the closed form by hand
    (0, 20, 0.0, 0.1611), (1, 20, 0.0089, 0.2361), (19, 20, 0.7639, 0.9911), (20, 20, 0.8389, 1.0),
]


def _rate(k: int, n: int) -> list[EpisodeRecord]:
    return [_record(i, i < k, i < k, 10, 5 if i < k else None, 0.0, 0.0, 0.0, 0.0, 0.0, False)
            for i in range(n)]


@pytest.mark.parametrize(("k", "n", "lower", "upper"), NEWCOMBE + HAND)
def test_wilson_interval_matches_the_published_values(k, n, lower, upper):
    low, high = summarize(_rate(k, n))["success_ci95"]
    assert low == pytest.approx(lower, abs=5e-5) and high == pytest.approx(upper, abs=5e-5)
    assert 0.0 <= low <= k / n <= high <= 1.0
    if k == 0:
        assert low == 0.0  # exactly: the bound, not the formula's rounding of it
    if k == n:
        assert high == 1.0


@pytest.mark.parametrize("n", range(1, 61))
def test_the_bounds_at_no_success_and_all_successes_are_exactly_0_and_1(n):
    # The closed form leaves a rounding residue at k = 0 or k = n for some n (k = 0 at n = 3,
    # k = n at n = 10): the reported bound is the exact one for every n.
    assert summarize(_rate(0, n))["success_ci95"][0] == 0.0
    assert summarize(_rate(n, n))["success_ci95"][1] == 1.0


# ---------------------------------------------------------------------- benchmark cells
class _Bar:
    """A stand-in progress bar that keeps what it was made with and the counts it was given."""

    made: ClassVar[list] = []

    def __init__(self, **kwargs):
        self.kwargs, self.counts = kwargs, []
        _Bar.made.append(self)

    def update(self, n):
        self.counts.append(n)

    def close(self):
        self.counts.append("closed")


def test_every_cell_gets_each_seeded_episode_once_in_order_whatever_order_chunks_finish(
        monkeypatch):
    from purl_gym_agents.experiments import benchmark as bench

    def last_chunk_first(function, jobs, executor, workers, address):
        # The jobs go where they were asked to (a Ray cluster found by "auto" here).
        assert function is bench._run_chunk and (executor, workers, address) == ("ray", 2, "auto")
        for i in reversed(range(len(jobs))):  # the chunks come back in reverse order
            cell, seeds, first = jobs[i]
            yield i, [{**RECORDS[0].as_dict(), "episode": first + k, "seed": seed,
                       "disturbances": [cell.env_id, cell.base_model, cell.policy, cell.disturbance]}
                      for k, seed in enumerate(seeds)]

    monkeypatch.setattr(bench, "run_jobs", last_chunk_first)
    monkeypatch.setattr(bench, "tqdm", _Bar)
    _Bar.made.clear()
    results = bench.run_benchmark(["PurlReach-v0", "PurlCarry-v0"], ["random", "planner"], 5,
                                  seed=100, base_models=("kinematic", "wheels"), workers=2,
                                  executor="ray", address="auto", disturbances=("cube-drop",))
    # cube-drop applies to Carry, not to Reach: Carry has its cells twice, undisturbed first.
    assert list(results) == [bench.Cell(e, b, p, d) for e, d in
                             (("PurlReach-v0", ""), ("PurlCarry-v0", ""), ("PurlCarry-v0", "cube-drop"))
                             for b in ("kinematic", "wheels") for p in ("random", "planner")]
    for cell, records in results.items():
        assert [(r.episode, r.seed) for r in records] == [(i, 100 + i) for i in range(5)]
        assert all(r.disturbances == [cell.env_id, cell.base_model, cell.policy, cell.disturbance]
                   for r in records)
    # One progress bar counts the episodes as chunks finish: 12 cells of 5, in chunks of 3 and 2.
    (bar,) = _Bar.made
    assert bar.kwargs == {"total": 60, "initial": 0, "desc": "benchmark episodes", "unit": "ep",
                          "disable": False}
    assert bar.counts == [2, 3] * 12 + ["closed"]
    bench.run_benchmark(["PurlReach-v0"], ["random"], 2, workers=2, executor="ray", address="auto",
                        progress=False)
    assert _Bar.made[-1].kwargs["disable"] is True


def test_one_worker_runs_a_cell_as_one_chunk_and_many_share_the_episodes_evenly():
    from purl_gym_agents.experiments.benchmark import _chunks

    assert _chunks(episodes=5, seed=0, workers=1) == [([0, 1, 2, 3, 4], 0)]
    assert _chunks(episodes=3, seed=7, workers=3) == [([7], 0), ([8], 1), ([9], 2)]


def test_a_chunk_s_episodes_depend_on_their_seeds_only_and_run_in_the_cell_s_env():
    import gymnasium as gym

    from purl_gym_agents.common.rollout import run_episodes
    from purl_gym_agents.experiments.benchmark import _run_chunk
    from purl_gym_agents.loading.policies import load_policy

    cell = Cell("PurlReach-v0", "wheels", "random", "goal-move")
    pair = _run_chunk(cell, [7, 8], 3)
    kwargs = {"base_model": "wheels", "disturbances": ("goal-move",)}
    env = gym.make("PurlReach-v0", **kwargs)
    reference = run_episodes(load_policy("random", env, seed=8), "PurlReach-v0", 1, 8, kwargs,
                             progress=False)[0].as_dict()
    env.close()
    assert [(r["episode"], r["seed"]) for r in pair] == [(3, 7), (4, 8)]
    # The second episode of the chunk is the one evaluate runs alone from its seed.
    timing = {"compute_time_per_action", "episode"}
    assert {k: v for k, v in pair[1].items() if k not in timing} == \
        {k: v for k, v in reference.items() if k not in timing}
    assert [e["name"] for r in pair for e in r["disturbances"]] == ["goal-move", "goal-move"]
    (calm,) = _run_chunk(Cell("PurlReach-v0", "kinematic", "random"), [9], 0)  # undisturbed
    assert (calm["episode"], calm["seed"], calm["disturbances"]) == (0, 9, [])


# ---------------------------------------------------------------------- benchmark outputs
@pytest.fixture
def benchmark(tmp_path):
    # Written anew for each test (not once per module), so the code under each check runs
    # inside that test; into a folder that does not exist yet, parents included.
    out = tmp_path / "runs" / "first"
    cells = {Cell("PurlReach-v0", "kinematic", "planner"): RECORDS,
             Cell("PurlNavigate-v0", "wheels", "random"): OTHER}
    return out, write_outputs(cells, out, {"seed": 100, "episodes": 5})


def test_benchmark_json_holds_each_cell_and_every_summary_field(benchmark):
    out, report = benchmark
    text = (out / "benchmark.json").read_text()
    written = json.loads(text)
    assert written == report
    assert text.startswith('{\n  "seed": 100,\n')  # indented, one member per line
    files = written["files"]
    assert files[:3] == [str(out / n) for n in ("benchmark.json", "episodes.csv", "benchmark.md")]
    assert len(files) > 3 and all(f.endswith(".png") for f in files[3:])  # and the plots
    assert all(os.path.isfile(f) for f in files)
    assert written["seed"] == 100 and written["episodes"] == 5
    first, second = written["results"]
    assert (first["env"], first["base_model"], first["policy"]) == \
        ("PurlReach-v0", "kinematic", "planner")
    assert (second["env"], second["base_model"], second["policy"]) == \
        ("PurlNavigate-v0", "wheels", "random")
    cell_keys = ("env", "base_model", "policy", "disturbance", "disturbance_events")
    for row, records in ((first, RECORDS), (second, OTHER)):  # undisturbed cells
        assert row["disturbance"] == "" and row["disturbance_events"] == [[]] * len(records)
    _assert_summary({k: v for k, v in first.items() if k not in cell_keys}, SUMMARY)
    _assert_summary({k: v for k, v in second.items() if k not in cell_keys}, OTHER_SUMMARY)


def test_benchmark_writes_into_a_folder_that_exists(tmp_path):
    # purl-gym benchmark claims its --out folder before the episodes run, then writes into it.
    report = write_outputs({Cell("PurlReach-v0", "kinematic", "planner"): RECORDS}, tmp_path, {})
    assert all(os.path.isfile(f) for f in report["files"])


def test_benchmark_csv_has_one_row_per_episode_as_recorded(benchmark):
    out, _ = benchmark
    with open(out / "episodes.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(RECORDS) + len(OTHER)
    for row, record in zip(rows, RECORDS + OTHER, strict=True):
        assert row["env"] == ("PurlReach-v0" if record in RECORDS else "PurlNavigate-v0")
        assert row["episode"] == str(record.episode) and row["seed"] == str(record.seed)
        assert row["success"] == str(record.success)
        assert row["steps_to_success"] == ("" if record.steps_to_success is None
                                           else str(record.steps_to_success))
        assert float(row["final_distance"]) == record.final_distance
        assert json.loads(row["disturbances"]) == record.disturbances


def test_benchmark_markdown_rows_print_the_summaries(benchmark):
    out, _ = benchmark
    text = (out / "benchmark.md").read_text()
    lines = text.splitlines()
    assert lines[:2] == ["| env | base | policy | disturbance | success (95% CI) | success once | "
                         "final error (m) | steps to success | path (m) | joint disp. | energy | "
                         "ms/action |", "|---" * 12 + "|"]
    assert len(lines) == 4 and text.endswith(" |\n")
    # one rounding rule (rollout.format_metric): rates 3 decimals, other metrics 4 digits
    assert lines[2] == ("| PurlReach-v0 | kinematic | planner | - | 0.400 (0.118-0.769) | 0.600 | "
                        "0.8000 | 29.00 | 1.500 | 0.4000 | 2.100 | 3.000 |")
    assert lines[3] == ("| PurlNavigate-v0 | wheels | random | - | 0.000 (0.000-0.658) | 0.000 | "
                        "0.8000 | - | 3.000 | 2.000 | 4.000 | 20.00 |")


# ---------------------------------------------------------------------- purl-gym evaluate
def test_evaluate_prints_and_returns_the_hand_summary(monkeypatch, capsys):
    from purl_gym.cli import main
    from purl_gym_agents.experiments import evaluation

    calls = []

    def episodes(policy, env_id, episodes, seed, env_kwargs):
        calls.append((policy, env_id, episodes, seed, env_kwargs))
        return list(RECORDS)

    monkeypatch.setattr(evaluation, "run_episodes", episodes)
    assert main(["evaluate", "--policy", "planner", "--env", "PurlReach-v0", "--episodes", "5",
                 "--seed", "100", "--base-model", "wheels", "--control-type", "twist",
                 "--disturbance", "push", "--json"]) == 0
    kwargs = {"base_model": "wheels", "control_type": "twist", "disturbances": ("push",)}
    (policy, env_id, count, seed, env_kwargs), = calls  # the episodes run in the asked env
    assert (env_id, count, seed, env_kwargs) == ("PurlReach-v0", 5, 100, kwargs)
    assert policy.control_type == "twist"  # the policy was made for that env
    lines = capsys.readouterr().out.strip().splitlines()
    report = json.loads(lines[-1])
    assert (report["env"], report["policy"], report["seed"]) == ("PurlReach-v0", "planner", 100)
    assert {k: report[k] for k in kwargs} == {**kwargs, "disturbances": ["push"]}
    _assert_summary({k: report[k] for k in SUMMARY}, SUMMARY)
    assert report["per_episode"] == [r.as_dict() for r in RECORDS]
    text = "\n".join(lines[:-1])
    assert "PurlReach-v0  policy=planner  episodes=5  seed=100" in text
    assert "success_rate                0.400  (95% CI 0.118-0.769)" in text
    assert "success_once_rate           0.6" in text
    assert "final_distance              0.8" in text
    assert "steps_to_success            29" in text
    assert report["max_episode_steps"] == 150  # the id's time limit, stated


def test_evaluate_runs_its_episodes_under_the_time_limit_it_is_given(capsys):
    from purl_gym.cli import main

    assert main(["evaluate", "--policy", "random", "--env", "PurlReach-v0", "--episodes", "2",
                 "--max-episode-steps", "7", "--json"]) == 0
    report = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert report["max_episode_steps"] == 7
    assert [e["steps"] for e in report["per_episode"]] == [7, 7]  # truncated at 7, not 150


def test_the_benchmark_records_the_commit_its_cells_ran_at(monkeypatch, tmp_path):
    from purl_gym_agents.experiments import benchmark as bench

    heads = iter(["before-the-cells", "after-the-cells"])
    monkeypatch.setattr(bench, "_commit", lambda: next(heads))
    monkeypatch.setattr(bench, "_run_cells", lambda *args: {
        bench.Cell("PurlReach-v0", "kinematic", "random"): RECORDS})
    report = bench.benchmark(["PurlReach-v0"], ["random"], 5, lambda names: tmp_path,
                             base_models=("kinematic",))
    assert report["commit"] == "before-the-cells"  # a commit made during a long run is not it
