"""Stopped work resumes to the results of work never stopped: ``benchmark --resume DIR`` and
``collect --resume``, workers that die mid-benchmark, and a benchmark on a full disk.

The commands run as real child processes (``python -m purl_gym.cli``) that the tests kill
with SIGKILL at seeded points: once ``k`` journal entries (finished chunks, recorded
episodes) exist, ``k`` and a further delay drawn from a seeded generator. The resumed
outputs are compared with those of a run that was not stopped. A benchmark's outputs are
compared whole except for the measured compute times, the only fields that differ between
two runs: ``compute_time_per_action`` in episodes.csv, ``compute_time_per_action_ms`` in
benchmark.json, the ``ms/action`` column of benchmark.md and benchmark.json's
``wall_time_s`` (and the paths in benchmark.json's ``files`` and ``command``, which name the
run's own directory). The plots are compared byte
for byte, and so are the dataset's files. One kill point per command runs by default; the
20 of each command, and the workers killed mid-benchmark, are ``slow`` (test_executors.py
kills a pool worker in the default suite).
"""

from __future__ import annotations

import contextlib
import csv
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from purl_gym.cli import main
from purl_gym_agents.experiments.journal import ARGUMENTS_FILE, JOURNAL_DIR

psutil = pytest.importorskip("psutil")

BENCHMARK = ["benchmark", "--envs", "PurlReach-v0", "--policies", "random,planner",
             "--episodes", "4", "--seed", "3", "--base-models", "kinematic"]
"""Two cells of four episodes: with two workers, four chunks (journal entries)."""
SHORT = [*BENCHMARK[:5], "--episodes", "1", *BENCHMARK[7:]]
"""The same cells, one episode each."""
CHUNKS = 4
COLLECT = ["collect", "--policy", "random", "--env", "PurlReach-v0", "--episodes", "4",
           "--seed", "5", "--dataset", "reach-random"]
DATASET = Path("purl_gym", "reach-random-v0")
PLOTS = ("success_rates.png", "path_length.png", "joint_displacement_cost.png")
KILL_POINTS = 20


def _start(argv: list[str]) -> subprocess.Popen:
    """``purl-gym ARGV`` as a child process in a session of its own (its workers with it)."""
    return subprocess.Popen([sys.executable, "-m", "purl_gym.cli", *argv],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "OMP_NUM_THREADS": "1"}, start_new_session=True)


RAY_AGENTS = ("ray::DashboardAgent", "ray::RuntimeEnvAgent")
"""Ray's own node agents: after a driver is killed they wait out the dead GCS's timeouts
(more than 30 s) before they end, so they are ended here and not counted as left over."""


def _leftovers(child: subprocess.Popen, wait: float = 30.0) -> list[str]:
    """The processes of ``child``'s session (but Ray's :data:`RAY_AGENTS`) still there
    ``wait`` s after it ended; all are killed then, so that none outlives the test."""
    deadline = time.monotonic() + wait
    while True:
        left = [p for p in psutil.process_iter(["pid", "cmdline"])
                if _session(p.info["pid"]) == child.pid]
        titles = [" ".join(p.info["cmdline"] or []).strip()[:120] for p in left]
        counted = [t for t in titles if not t.startswith(RAY_AGENTS)]
        if not counted or time.monotonic() > deadline:
            break
        time.sleep(0.2)
    for p in left:
        with contextlib.suppress(psutil.NoSuchProcess):
            p.kill()
    return counted


def _session(pid: int) -> int | None:
    try:
        return os.getsid(pid)
    except OSError:
        return None


def _kill_at(argv: list[str], entries: Callable[[], int], k: int, delay: float) -> int:
    """Run ``purl-gym ARGV``, SIGKILL it ``delay`` s after ``entries()`` reached ``k``
    (``entries()`` is negative until the run has stored its arguments) and return its exit
    status (``-9``, or that of a run that ended first); no process of it may be left."""
    child = _start(argv)
    while child.poll() is None and entries() < k:
        time.sleep(0.02)
    time.sleep(delay)
    child.send_signal(signal.SIGKILL)
    status = child.wait()
    assert status in (0, -signal.SIGKILL), child.stderr.read()
    print(f"{argv[0]} killed at k={k} + {delay:.2f} s: {entries()} entries, "
          + ("killed" if status else "it had ended"))  # shown by pytest -rP
    assert _leftovers(child) == []
    return status


def _kill_point(index: int, entries: int) -> tuple[int, float]:
    """Kill point ``index``: after ``k`` of ``entries`` entries, and a delay in [0, 1) s."""
    rng = np.random.default_rng([27, index])
    return int(rng.integers(0, entries + 1)), float(rng.uniform(0.0, 1.0))


def _journal_entries(out: Path) -> Callable[[], int]:
    journal = out / JOURNAL_DIR

    def count() -> int:
        if not (journal / ARGUMENTS_FILE).is_file():
            return -1
        return len(list(journal.glob("chunk-*.json")))

    return count


def _whole(out: Path, episodes: int = 2 * 4) -> None:
    """Every file a stopped run left under ``out`` is whole: its JSON parses, its CSV has a
    row for each of the ``episodes``."""
    for path in out.rglob("*.json"):
        if not path.name.startswith("."):
            json.loads(path.read_text())
    if (out / "episodes.csv").exists():
        assert len(list(csv.DictReader(open(out / "episodes.csv")))) == episodes


def _outputs(out: Path) -> dict:
    """A benchmark's outputs less the measured compute times (see the module docstring)."""
    report = json.loads((out / "benchmark.json").read_text())
    for row in report["results"]:
        del row["compute_time_per_action_ms"]
    report["files"] = [Path(f).relative_to(out).as_posix() for f in report["files"]]
    del report["wall_time_s"]
    assert report["command"].endswith(f"--out {out}")
    report["command"] = report["command"].removesuffix(str(out))
    rows = list(csv.DictReader(open(out / "episodes.csv")))
    for row in rows:
        del row["compute_time_per_action"]
    table = [line.rsplit("|", 2)[0] for line in (out / "benchmark.md").read_text().splitlines()]
    return {"benchmark.json": report, "episodes.csv": rows, "benchmark.md": table,
            **{name: (out / name).read_bytes() for name in PLOTS}}


@pytest.fixture(scope="module")
def finished(tmp_path_factory) -> Path:
    """The directory of the benchmark run once without a stop (in this process, one worker);
    tests may not change it."""
    out = tmp_path_factory.mktemp("uninterrupted")
    assert main([*BENCHMARK, "--out", str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def uninterrupted(finished) -> dict:
    """The outputs of the benchmark run once without a stop."""
    return _outputs(finished)


def _stopped(tmp_path: Path, index: int, where: list[str]) -> Path:
    """The directory of the benchmark killed at kill point ``index``, every file in it whole."""
    out = tmp_path / f"bench{index}"
    k, delay = _kill_point(index, CHUNKS)
    _kill_at([*BENCHMARK, "--out", str(out), *where], _journal_entries(out), k, delay)
    _whole(out)
    return out


def _same_outputs(out: Path, uninterrupted: dict, backend: str) -> None:
    outputs = _outputs(out)
    assert outputs["benchmark.json"].pop("backend") == backend
    assert outputs == {**uninterrupted, "benchmark.json": {
        k: v for k, v in uninterrupted["benchmark.json"].items() if k != "backend"}}


def test_benchmark_killed_at_a_seeded_point_resumes_to_the_same_outputs(tmp_path, uninterrupted,
                                                                        capsys):
    """Killed with two workers (two-episode chunks), resumed with one (four-episode chunks,
    split where the journal holds part of them); then resumed again, finished."""
    out = _stopped(tmp_path, 0, ["--workers", "2"])
    done = {p.name: p.read_bytes() for p in (out / JOURNAL_DIR).glob("chunk-*.json")}
    assert main(["benchmark", "--resume", str(out)]) == 0
    assert _outputs(out) == uninterrupted
    assert all((out / JOURNAL_DIR / name).read_bytes() == data for name, data in done.items())
    # a finished run: nothing runs, nothing changes
    before = {p: p.stat().st_mtime_ns for p in out.rglob("*")}
    capsys.readouterr()
    assert main(["benchmark", "--resume", str(out), "--json"]) == 0
    printed = capsys.readouterr().out
    assert f"nothing to run: the benchmark in {out} is complete" in printed
    assert json.loads(printed.splitlines()[-1]) == json.loads((out / "benchmark.json").read_text())
    assert {p: p.stat().st_mtime_ns for p in out.rglob("*")} == before


@pytest.mark.slow
@pytest.mark.parametrize("backend", ["process", "ray"])
@pytest.mark.parametrize("index", range(KILL_POINTS))
def test_benchmark_resumes_from_every_kill_point(tmp_path, uninterrupted, index, backend):
    """Killed and resumed with the same two workers, in processes and on Ray."""
    if backend == "ray":
        pytest.importorskip("ray")
    where = ["--workers", "2", "--backend", backend]
    out = _stopped(tmp_path, index, where)
    resumed = _start(["benchmark", "--resume", str(out), *where])
    assert resumed.wait() == 0, resumed.stderr.read()
    _same_outputs(out, uninterrupted, backend)


def _one_line_error(capsys, status: int) -> str:
    """The error of a command that failed: one ``purl-gym: error:`` line, the last on stderr
    (after the progress bar of one that failed while running), and no traceback."""
    assert status == 2
    err = capsys.readouterr().err.strip().splitlines()
    errors = [line for line in err if line.startswith("purl-gym")]
    assert errors == [err[-1]] and err[-1].startswith("purl-gym: error: "), err
    assert not any("Traceback" in line for line in err), err
    return err[-1]


def test_resume_refuses_other_arguments_overwrite_and_a_directory_without_a_run(
        tmp_path, capsys, finished):
    missing = _one_line_error(capsys, main(["benchmark", "--resume", str(tmp_path)]))
    assert f"--resume {tmp_path}: no benchmark to resume there" in missing
    out = finished
    other = _one_line_error(capsys, main(["benchmark", "--resume", str(out), "--episodes", "3",
                                          "--policies", "random"]))
    assert "--episodes 4 (given 3)" in other and "--policies random,planner (given random)" in other
    both = _one_line_error(capsys, main(["benchmark", "--resume", str(out), "--overwrite"]))
    assert "--overwrite" in both and "give one of them" in both
    unnamed = _one_line_error(capsys, main(["benchmark", "--policies", "random", "--out",
                                            str(tmp_path / "new")]))
    assert "--envs is required" in unnamed


@pytest.mark.slow
def test_benchmark_survives_a_killed_worker_process(tmp_path, uninterrupted):
    """SIGKILL of a pool worker mid-benchmark: its chunks run again, the outputs are the same."""
    out = tmp_path / "bench"
    child = _start([*BENCHMARK, "--out", str(out), "--workers", "2"])
    entries = _journal_entries(out)
    while child.poll() is None and entries() < 1:
        time.sleep(0.02)
    workers = [p for p in psutil.Process(child.pid).children()
               if "spawn_main" in " ".join(p.cmdline())]
    assert workers, "the run ended before a worker could be killed"
    workers[0].send_signal(signal.SIGKILL)
    assert child.wait() == 0, child.stderr.read()
    assert _leftovers(child) == []
    assert entries() == CHUNKS
    _same_outputs(out, uninterrupted, "process")


@pytest.mark.slow
def test_benchmark_survives_a_killed_ray_worker(tmp_path, uninterrupted):
    """SIGKILL of the Ray worker running a chunk (process title ``ray::_run_chunk``): Ray
    runs the task again, the outputs are the same."""
    pytest.importorskip("ray")
    out = tmp_path / "bench"
    child = _start([*BENCHMARK, "--out", str(out), "--workers", "2", "--backend", "ray"])
    running: list = []
    while child.poll() is None and not running:
        running = [p for p in psutil.Process(child.pid).children(recursive=True)
                   if _title(p).startswith("ray::_run_chunk")]
        time.sleep(0.05)
    assert running, "the run ended before a Ray worker could be killed"
    running[0].send_signal(signal.SIGKILL)
    assert child.wait() == 0, child.stderr.read()
    _leftovers(child)  # Ray's own processes end some time after the driver
    _same_outputs(out, uninterrupted, "ray")


def _title(process) -> str:
    try:
        return " ".join(process.cmdline())
    except psutil.Error:
        return ""


def test_benchmark_on_a_full_disk_is_one_line_naming_the_file(tmpfs, finished, capsys):
    disk = tmpfs("256k")
    (disk / "earlier").mkdir()
    earlier = (finished / "benchmark.json").read_bytes()
    (disk / "earlier" / "benchmark.json").write_bytes(earlier)
    free = os.statvfs(disk).f_bavail * os.statvfs(disk).f_frsize
    (disk / "filler").write_bytes(b"\0" * (free - 48 * 1024))  # the journal fits, not the plots
    error = _one_line_error(capsys, main([*SHORT, "--out", str(disk / "full")]))
    assert "no space left on the device to write" in error and str(disk / "full") in error
    assert (disk / "earlier" / "benchmark.json").read_bytes() == earlier
    _whole(disk / "full", 2)


# ------------------------------------------------------------------------------- collect

def _dataset_files(root: Path) -> dict[str, bytes]:
    return {p.relative_to(root).as_posix(): p.read_bytes()
            for p in sorted((root / DATASET).rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def collected(tmp_path_factory) -> dict[str, bytes]:
    """The files of the dataset collected once without a stop."""
    root = tmp_path_factory.mktemp("collected")
    child = _start([*COLLECT, "--data-path", str(root)])
    assert child.wait() == 0, child.stderr.read()
    return _dataset_files(root)


def _partial_entries(root: Path) -> Callable[[], int]:
    store = root / ".partial" / DATASET

    def count() -> int:
        if not (store / ARGUMENTS_FILE).is_file():
            return -1
        return len(list(store.glob("episode-*.pkl")))

    return count


def _listed(root: Path) -> dict:
    """``minari.list_local_datasets()`` of the datasets directory ``root``, as a new process
    sees it."""
    listing = subprocess.run([sys.executable, "-c", "import json, minari; print(json.dumps("
                              "{k: v['total_episodes'] for k, v in "
                              "minari.list_local_datasets().items()}))"],
                             capture_output=True, text=True, check=True,
                             env={**os.environ, "MINARI_DATASETS_PATH": str(root)})
    return json.loads(listing.stdout.splitlines()[-1])


def _collect_resumes(tmp_path: Path, index: int, collected: dict[str, bytes]) -> None:
    root = tmp_path / f"data{index}"
    k, delay = _kill_point(index, 4)
    _kill_at([*COLLECT, "--data-path", str(root)], _partial_entries(root), k, delay)
    assert _listed(root) in ({}, {"purl_gym/reach-random-v0": 4})  # never a half dataset
    resumed = _start([*COLLECT, "--data-path", str(root), "--resume"])
    assert resumed.wait() == 0, resumed.stderr.read()
    assert _dataset_files(root) == collected
    assert not (root / ".partial").exists()


def test_collect_killed_at_a_seeded_point_resumes_to_the_same_dataset(tmp_path, collected,
                                                                     monkeypatch):
    pytest.importorskip("minari")
    _collect_resumes(tmp_path, 0, collected)
    # a complete dataset: nothing runs, nothing changes
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path))  # collect sets it
    root = tmp_path / "data0"
    before = {p: p.stat().st_mtime_ns for p in root.rglob("*")}
    assert main([*COLLECT, "--data-path", str(root), "--resume"]) == 0
    assert {p: p.stat().st_mtime_ns for p in root.rglob("*")} == before


@pytest.mark.slow
@pytest.mark.parametrize("index", range(KILL_POINTS))
def test_collect_resumes_from_every_kill_point(tmp_path, collected, index):
    pytest.importorskip("minari")
    _collect_resumes(tmp_path, index, collected)


def test_collect_refuses_a_stopped_collection_without_resume_and_other_arguments(
        tmp_path, capsys, monkeypatch):
    pytest.importorskip("minari")
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path))  # collect sets it
    root = tmp_path / "data"
    _kill_at([*COLLECT, "--data-path", str(root)], _partial_entries(root), 1, 0.0)
    argv = [*COLLECT, "--data-path", str(root)]
    stopped = _one_line_error(capsys, main(argv))
    assert "a stopped collection of purl_gym/reach-random-v0" in stopped and "--resume" in stopped
    other = _one_line_error(capsys, main([*argv, "--resume", "--seed", "6"]))
    assert "--seed 5 (given 6)" in other
    both = _one_line_error(capsys, main([*argv, "--resume", "--overwrite"]))
    assert "give one of them" in both
