"""Atomic writes: a kill or a full disk never leaves a truncated result (purl_gym.files)."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from purl_gym.files import DiskFullError, atomic_path, write_text


def test_write_replaces_whole_file_and_leaves_no_temporary(tmp_path: Path) -> None:
    target = tmp_path / "result.json"
    write_text(target, "old")
    write_text(target, json.dumps({"new": 1}))
    assert json.loads(target.read_text()) == {"new": 1}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["result.json"]


def test_temporary_keeps_the_suffix_writers_add(tmp_path: Path) -> None:
    # np.savez adds .npz and SB3's save .zip unless the path already ends with them
    with atomic_path(tmp_path / "model.zip") as tmp:
        assert tmp.suffix == ".zip" and tmp.parent == tmp_path and tmp.name.startswith(".")
        tmp.write_bytes(b"zip")
    assert (tmp_path / "model.zip").read_bytes() == b"zip"


def test_failing_writer_leaves_the_earlier_file(tmp_path: Path) -> None:
    target = tmp_path / "episodes.csv"
    write_text(target, "a,b\n1,2\n")
    with pytest.raises(RuntimeError, match="mid-write"), atomic_path(target) as tmp:
        tmp.write_text("a,b\n3,")
        raise RuntimeError("mid-write")
    assert target.read_text() == "a,b\n1,2\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["episodes.csv"]


def test_killed_writer_never_leaves_a_truncated_file(tmp_path: Path) -> None:
    """A child process rewriting a file in a loop is killed (SIGKILL) mid-run: the file is
    one of the whole versions it wrote, never part of one."""
    target = tmp_path / "report.json"
    script = textwrap.dedent(f"""
        import json, sys
        from purl_gym.files import write_text
        i = 0
        while True:
            write_text({str(target)!r}, json.dumps({{"i": i, "pad": "x" * 200_000}}))
            i += 1
            if i == 3:
                print("ready", flush=True)
    """)
    child = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    assert child.stdout is not None and child.stdout.readline().strip() == "ready"
    child.send_signal(signal.SIGKILL)
    child.wait()
    report = json.loads(target.read_text())
    assert report["i"] >= 2 and len(report["pad"]) == 200_000


@pytest.fixture
def small_disk(tmpfs) -> Path:
    """A 64 KiB tmpfs, where this machine lets the test mount one."""
    return tmpfs("64k")


def test_full_disk_is_a_clear_error_and_keeps_earlier_results(small_disk: Path) -> None:
    target = small_disk / "benchmark.json"
    write_text(target, '{"earlier": true}')
    with pytest.raises(DiskFullError, match=r"no space left on the device to write .*benchmark"):
        write_text(target, "x" * 1_000_000)
    assert json.loads(target.read_text()) == {"earlier": True}
    assert sorted(p.name for p in small_disk.iterdir()) == ["benchmark.json"]
