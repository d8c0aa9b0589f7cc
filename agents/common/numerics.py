"""Floating-point settings that make training and evaluation reproduce across x86 CPUs.

torch's CPU builds do their dense algebra in Intel MKL, which picks its kernels by the
processor's instruction set at run time: on an AVX-512 machine a SAC update sums in another
order than on an AVX2 machine, so the same seed and command train different agents. MKL's
conditional numerical reproducibility branch (``MKL_CBWR``) fixes the kernels to one
instruction set; ATen's own vectorised kernels are fixed the same way by
``ATEN_CPU_CAPABILITY``. With :data:`REPRODUCIBLE_NUMERICS` in force before the first torch
computation of the process, a run gives the same numbers on every CPU that has AVX2
(measured and tested in ``tests/test_numerics.py``; docs/learners.md has the experiment).
"""

from __future__ import annotations

import os
import platform
import sys
import warnings
from typing import Any

__all__ = ["REPRODUCIBLE_NUMERICS", "X86_MACHINES", "numerics_record", "pin_numerics"]

REPRODUCIBLE_NUMERICS: dict[str, str] = {"MKL_CBWR": "AVX2", "ATEN_CPU_CAPABILITY": "avx2"}
"""Environment variables of the reproducible kernels; a value the user set already wins."""
X86_MACHINES = ("x86_64", "amd64")
"""``platform.machine()`` of the processors (lower case) whose kernels the pin fixes to AVX2."""


def pin_numerics() -> dict[str, str]:
    """Put :data:`REPRODUCIBLE_NUMERICS` into the environment where unset; the values in force.

    MKL reads ``MKL_CBWR`` at its first call and ATen ``ATEN_CPU_CAPABILITY`` at its first
    dispatch, so this must run before the process computes anything with torch (the
    ``purl-gym`` command line calls it first thing). Called too late, when torch has already
    dispatched with other kernels, it warns: the run's numbers then differ from the same
    command's in a fresh process.
    """
    for name, value in REPRODUCIBLE_NUMERICS.items():
        os.environ.setdefault(name, value)
    pinned = {name: os.environ[name] for name in REPRODUCIBLE_NUMERICS}
    torch = sys.modules.get("torch")
    if torch is not None and platform.machine().lower() in X86_MACHINES:
        in_force = torch.backends.cpu.get_cpu_capability()
        if in_force != pinned["ATEN_CPU_CAPABILITY"].upper():
            warnings.warn(f"torch computed with its {in_force} kernels before the reproducible "
                          f"ones (ATEN_CPU_CAPABILITY={pinned['ATEN_CPU_CAPABILITY']}) were "
                          "pinned, so this process's training will not reproduce the same "
                          "command run in a fresh one; call purl_gym_agents.common.numerics."
                          "pin_numerics() before anything computes with torch",
                          RuntimeWarning, stacklevel=2)
    return pinned


def numerics_record() -> dict[str, Any]:
    """What decided a run's floating point: the settings, torch and the processor."""
    import torch

    return {**{name: os.environ.get(name) for name in REPRODUCIBLE_NUMERICS},
            "torch": str(torch.__version__), "torch_cpu_capability": torch.backends.cpu.get_cpu_capability(),
            "torch_threads": torch.get_num_threads(), "machine": platform.machine(),
            "processor": _processor()}


def _processor() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()
