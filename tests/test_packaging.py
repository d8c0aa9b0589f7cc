"""What ``pip install .`` installs: the wheel built from the checkout, installed into a fresh
venv that reaches this environment's dependencies (numpy, gymnasium, pybullet ...) through a
``.pth`` line but not the development install, and examined from outside the repository."""

from __future__ import annotations

import json
import os
import site
import subprocess
import sys
import textwrap
import venv
import zipfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
# Source folder -> import name of what it installs as (pyproject's [tool.setuptools.package-dir]).
FOLDERS = {"purl_gym": "purl_gym", "agents": "purl_gym_agents", "envs_assets": "purl_gym.assets"}
# The public registry, written out: nine environment ids.
ENV_IDS = {"PurlReach-v0", "PurlReachDense-v0", "PurlCarry-v0", "PurlCarryDense-v0",
           "PurlPickAndPlace-v0", "PurlPickAndPlaceDense-v0", "PurlNavigate-v0",
           "PurlNavigateDense-v0", "MKMotionPattern-v0"}
SHIPPED_DATA = {  # source folder -> the data files the installed package must hold
    "envs_assets": ["*.urdf"],
    "agents": ["hyperparams/*.yml", "pretrained/*/*/model.zip", "pretrained/*/*/config.yml",
               "pretrained/*/*/source.yml", "pretrained/planner-residual/*/*/model.zip",
               "pretrained/planner-residual/*/*/config.yml",
               "pretrained/planner-residual/*/*/source.yml"],
}

INSPECT = textwrap.dedent("""
    import importlib.metadata, importlib.resources, json, sys
    import purl_gym, purl_gym_agents
    dist = importlib.metadata.distribution("purl-gym")
    print(json.dumps({
        "sys_path": sys.path,
        "purl_gym": purl_gym.__file__,
        "purl_gym_agents": purl_gym_agents.__file__,
        "assets": str(importlib.resources.files("purl_gym.assets")),
        "agents": str(importlib.resources.files("purl_gym_agents")),
        "dist": str(dist.locate_file("")),
        "scripts": {e.name: e.value for e in dist.entry_points if e.group == "console_scripts"},
    }))
""")


def _source_packages() -> set[str]:
    """Dotted names of every folder of the checkout's packages that holds Python code."""
    packages = set()
    for folder, name in FOLDERS.items():
        for module in (REPO / folder).rglob("*.py"):
            parts = module.parent.relative_to(REPO / folder).parts
            if "__pycache__" not in parts:
                packages.add(".".join((name, *parts)))
    return packages


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """(wheel, venv folder, its site-packages): the checkout's wheel installed into a new venv."""
    root = tmp_path_factory.mktemp("packaging")
    pip = [sys.executable, "-m", "pip"]
    subprocess.run([*pip, "wheel", "--no-deps", "--no-build-isolation", "-q", "-w",
                    str(root / "dist"), str(REPO)], check=True, capture_output=True)
    (wheel,) = (root / "dist").glob("purl_gym-*.whl")
    env = root / "venv"
    venv.create(env, with_pip=False)
    python = env / "bin" / "python"
    purelib = "import sysconfig; print(sysconfig.get_path('purelib'))"
    target = Path(subprocess.run([str(python), "-c", purelib], check=True, capture_output=True,
                                 text=True).stdout.strip())
    # A path line, not the development install's .pth files: those are not processed from here.
    (target / "dependencies.pth").write_text("\n".join(site.getsitepackages()) + "\n")
    subprocess.run([*pip, "--python", str(python), "install", "--no-deps", "--no-index", "-q",
                    str(wheel)], check=True, capture_output=True)
    return wheel, env, target


def _run(command: list[str], cwd: Path) -> str:
    environ = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "COV_"))}
    result = subprocess.run(command, cwd=cwd, env={**environ, "OMP_NUM_THREADS": "1"},
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    return result.stdout


def test_wheel_holds_every_source_package_and_no_docs(installed):
    wheel = installed[0]
    names = zipfile.ZipFile(wheel).namelist()
    in_wheel = {".".join(Path(n).parent.parts) for n in names if n.endswith(".py")}
    missing = _source_packages() - in_wheel
    assert not missing, f"source packages not in the wheel (pyproject's packages list): {missing}"
    tops = {n.split("/")[0] for n in names}
    (metadata,) = [t for t in tops if t.endswith(".dist-info")]
    assert tops - {metadata} == {"purl_gym", "purl_gym_agents"}
    assert not [n for n in names if n.endswith((".md", ".rst", ".ipynb"))
                or "/docs/" in n or "/tests/" in n]


def test_installed_package_is_imported_from_the_venv_with_its_data(installed, tmp_path):
    _, env, target = installed
    seen = json.loads(_run([str(env / "bin" / "python"), "-c", INSPECT], tmp_path).splitlines()[-1])
    path = [(tmp_path / p).resolve() for p in seen["sys_path"]]
    assert REPO not in path and REPO / "agents" not in path, "the checkout is on the path"
    for key in ("purl_gym", "purl_gym_agents", "assets", "agents", "dist"):
        assert Path(seen[key]).is_relative_to(target), (key, seen[key])
    for folder, patterns in SHIPPED_DATA.items():
        installed_dir = Path(seen["assets" if folder == "envs_assets" else "agents"])
        for pattern in patterns:
            shipped = sorted(p.relative_to(REPO / folder) for p in (REPO / folder).glob(pattern))
            assert shipped, pattern  # the checkout has something to ship
            for relative in shipped:
                copy = installed_dir / relative
                assert copy.is_file(), f"{relative} not installed"
                assert copy.read_bytes() == (REPO / folder / relative).read_bytes()
    assert seen["scripts"] == {"purl-gym": "purl_gym.cli:main"}


def test_console_script_lists_the_nine_environments(installed, tmp_path):
    _, env, _ = installed
    script = env / "bin" / "purl-gym"
    assert script.read_text().splitlines()[0] == f"#!{env / 'bin' / 'python'}"
    for command in ([str(script)], [str(env / "bin" / "python"), "-m", "purl_gym.cli"]):
        last = _run([*command, "list", "--json"], tmp_path).splitlines()[-1]
        ids = [e["id"] for e in json.loads(last)["environments"]]
        assert sorted(ids) == sorted(ENV_IDS), command
