"""The command line: every command explains itself, and --json ends with one JSON object."""

from __future__ import annotations

import json

import pytest

import purl_gym
from purl_gym.cli import COMMANDS, main


@pytest.mark.parametrize("words", list(COMMANDS), ids=" ".join)
def test_every_command_has_help(words, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main([*words, "--help"])
    assert exit_info.value.code == 0
    out = capsys.readouterr().out
    assert "--json" in out and len(out.splitlines()) > 3


def test_top_level_help_lists_every_command(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    out = capsys.readouterr().out
    for words in COMMANDS:
        assert words[0] in out


@pytest.mark.parametrize(("command", "read", "expected"), [
    (["list"], lambda r: [e["id"] for e in r["environments"]], list(purl_gym.ENV_IDS)),
    (["info", "--geometry", "paper-sim"], lambda r: r["parameters"]["name"], "paper-sim"),
])
def test_json_is_the_last_line(command, read, expected, capsys):
    assert main([*command, "--json"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert read(json.loads(lines[-1])) == expected
    assert all(not line.startswith("{") for line in lines[:-1])  # one object, the last line


def test_info_reports_versions_and_the_parameters(capsys):
    main(["info", "--json"])
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert result["versions"]["pybullet"] and result["parameters"]["a2"] == 0.22


def test_info_says_which_packages_are_not_installed(monkeypatch, capsys):
    """A plain install has no torch: info reports it as missing instead of failing."""
    from importlib import metadata

    version = metadata.version

    def without_torch(name):
        if name == "torch":
            raise metadata.PackageNotFoundError(name)
        return version(name)

    monkeypatch.setattr(metadata, "version", without_torch)
    assert main(["info", "--json"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    versions = json.loads(lines[-1])["versions"]
    assert versions["torch"] is None and versions["numpy"] == version("numpy")
    assert [line.split(maxsplit=1) for line in lines if line.startswith("torch ")] == \
        [["torch", "not installed"]]


def test_no_command_prints_help_and_fails(capsys):
    assert main([]) == 2
    assert "COMMAND" in capsys.readouterr().out
