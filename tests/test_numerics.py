"""Training arithmetic reproduces across CPUs with the pinned kernels (purl_gym_agents.common.numerics).

Another machine is emulated on this one: ``MKL_ENABLE_INSTRUCTIONS=AVX2`` and
``ATEN_CPU_CAPABILITY=avx2`` make MKL and ATen dispatch as on a CPU without AVX-512. A SAC-sized
update loop (two 64-unit layers, Adam, batch 256) then gives other weights than the native run,
unless the reproducible kernels are pinned, which makes the two runs bitwise equal.
"""

from __future__ import annotations

import functools
import os
import platform
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from purl_gym_agents.common.numerics import REPRODUCIBLE_NUMERICS, X86_MACHINES, pin_numerics

UPDATES = """
import hashlib, torch
torch.set_num_threads(1)
g = torch.Generator().manual_seed(0)
net = torch.nn.Sequential(torch.nn.Linear(40, 64), torch.nn.ReLU(), torch.nn.Linear(64, 64),
                          torch.nn.ReLU(), torch.nn.Linear(64, 9))
with torch.no_grad():
    for p in net.parameters():
        p.copy_(torch.randn(p.shape, generator=g) * 0.1)
opt = torch.optim.Adam(net.parameters(), lr=3e-4)
x, y = torch.randn(256, 40, generator=g), torch.randn(256, 9, generator=g)
for _ in range(50):
    loss = ((net(x) - y) ** 2).mean()
    opt.zero_grad(); loss.backward(); opt.step()
print(hashlib.sha256(b"".join(p.detach().numpy().tobytes() for p in net.parameters())).hexdigest())
"""
CAPABILITY = "import torch; print(torch.backends.cpu.get_cpu_capability())"
AVX2_MACHINE = {"MKL_ENABLE_INSTRUCTIONS": "AVX2", "ATEN_CPU_CAPABILITY": "avx2"}


def _digest(pinned: bool, emulate_avx2: bool) -> str:
    env = {k: v for k, v in os.environ.items() if k not in (*REPRODUCIBLE_NUMERICS, *AVX2_MACHINE)}
    env["OMP_NUM_THREADS"] = "1"
    if emulate_avx2:
        env.update(AVX2_MACHINE)
    if pinned:
        env.update({k: v for k, v in REPRODUCIBLE_NUMERICS.items() if k not in env})
    out = subprocess.run([sys.executable, "-c", UPDATES], env=env, capture_output=True, text=True,
                         check=True, timeout=120)
    return out.stdout.split()[-1]


def test_pinned_kernels_give_the_same_weights_on_another_instruction_set():
    assert _digest(pinned=True, emulate_avx2=False) == _digest(pinned=True, emulate_avx2=True)


def _unpinned(script: str) -> str:
    """The last word ``script`` prints in a fresh process without the pinned kernels."""
    env = {k: v for k, v in os.environ.items() if k not in REPRODUCIBLE_NUMERICS}
    out = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True,
                         text=True, check=True, timeout=120)
    return out.stdout.split()[-1]


def _intel_avx512() -> bool:
    """Whether MKL takes its AVX-512 kernels here unpinned: on an Intel processor with AVX-512.
    On others (an AMD EPYC with AVX-512 among them) it runs its AVX2 kernels pinned or not.
    The capability is read in a fresh process: this one runs pinned (tests/conftest.py)."""
    cpuinfo = Path("/proc/cpuinfo")
    intel = cpuinfo.is_file() and "GenuineIntel" in cpuinfo.read_text()
    return intel and _native_capability() == "AVX512"


@functools.cache
def _native_capability() -> str:
    """ATen's kernels here unpinned (``"not x86"`` off x86, where no AVX kernel is pinned)."""
    if platform.machine().lower() not in X86_MACHINES:
        return "not x86"
    return _unpinned(CAPABILITY)


@pytest.mark.skipif(not _intel_avx512(),
                    reason="the machine dependence shows between MKL's AVX-512 kernels (Intel "
                           "processors) and its AVX2 ones")
def test_without_the_pin_the_instruction_set_changes_the_weights():
    assert _digest(pinned=False, emulate_avx2=False) != _digest(pinned=False, emulate_avx2=True)


def test_pin_keeps_a_value_the_user_set(monkeypatch):
    monkeypatch.setenv("MKL_CBWR", "COMPATIBLE")
    monkeypatch.delenv("ATEN_CPU_CAPABILITY", raising=False)
    assert pin_numerics() == {"MKL_CBWR": "COMPATIBLE", "ATEN_CPU_CAPABILITY": "avx2"}


@pytest.mark.skipif(_native_capability() in ("not x86", "DEFAULT", "NO AVX"),
                    reason="a processor without AVX2 runs its own kernels pinned or not")
def test_the_test_process_runs_the_pinned_kernels():
    assert torch.backends.cpu.get_cpu_capability() == "AVX2"


LATE = """
import warnings, torch
torch.ones(4).add(1)  # torch dispatches before the pin: its kernels are fixed from here on
from purl_gym_agents.common.numerics import pin_numerics
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    pin_numerics()
print(len(caught) and "late:" + str(caught[0].message).replace(" ", "_"))
"""


@pytest.mark.skipif(_native_capability() != "AVX512",
                    reason="only where the native kernels are not the pinned ones does a late "
                           "pin change anything")
def test_a_pin_after_torch_computed_warns_that_the_run_will_not_reproduce():
    said = _unpinned(LATE)
    assert said.startswith("late:") and "will_not_reproduce" in said
    assert _unpinned(LATE.replace("torch.ones(4).add(1)", "pass")) == "0"
