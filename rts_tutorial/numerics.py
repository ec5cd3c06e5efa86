"""What arithmetic a run used: CPU, BLAS library and kernel, torch's CPU capability.

Hopper is chaotic: the last bits of a matrix product, which differ between BLAS kernels and CPUs,
change whole trajectories. Results of live runs therefore agree across machines *statistically*,
not digit for digit; on the same machine, with the same kernels and seeds, they are identical
bytes. Every summary records :func:`numerics` so that a reader can tell which case applies
(``docs/numbers.md`` states the rule the tests and notebooks follow).

The kernels can be changed without changing the machine, which is how CI stands in for another
CPU: ``OPENBLAS_CORETYPE`` (numpy's OpenBLAS, used by the per-step actor) and
``ATEN_CPU_CAPABILITY`` (torch's vectorised kernels); :data:`KERNEL_VARIABLES` lists what is read.
"""

from __future__ import annotations

import os
import platform
from typing import Any

__all__ = ["KERNEL_VARIABLES", "numerics", "cpu_model"]

#: Environment variables that select arithmetic kernels (recorded when set).
KERNEL_VARIABLES = ("OPENBLAS_CORETYPE", "ATEN_CPU_CAPABILITY", "MKL_ENABLE_INSTRUCTIONS", "MKL_CBWR")


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo`` on Linux, else :func:`platform.processor`)."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def _cpu_flags() -> list[str]:
    """The vector-instruction flags of the CPU that matter to BLAS kernels (Linux only)."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("flags"):
                    flags = set(line.split(":", 1)[1].split())
                    return sorted(f for f in flags if f in {"avx", "avx2", "fma", "avx512f", "avx512_bf16", "amx_tile"})
    except OSError:
        pass
    return []


def numerics() -> dict[str, Any]:
    """The CPU, each BLAS / OpenMP library (via threadpoolctl) and torch's CPU capability.

    >>> sorted(numerics())
    ['blas', 'cpu', 'cpu_flags', 'kernel_variables', 'machine', 'torch_blas', 'torch_cpu_capability']
    """
    import scipy.linalg  # noqa: F401  (loads scipy's own OpenBLAS: the list must not depend on what ran before)
    import torch
    from threadpoolctl import threadpool_info

    blas = [
        {k: lib.get(k) for k in ("internal_api", "version", "architecture", "num_threads", "prefix")}
        for lib in sorted(
            threadpool_info(),
            key=lambda lib: tuple(str(lib.get(k) or "") for k in ("internal_api", "prefix", "version")),
        )
    ]  # sorted: threadpoolctl lists libraries in load order, which varies between processes
    return {
        "cpu": cpu_model(),
        "machine": platform.machine(),
        "cpu_flags": _cpu_flags(),
        "blas": blas,
        "torch_cpu_capability": torch.backends.cpu.get_cpu_capability(),
        "torch_blas": "mkl" if torch.backends.mkl.is_available() else "other",
        "kernel_variables": {v: os.environ[v] for v in KERNEL_VARIABLES if v in os.environ},
    }
