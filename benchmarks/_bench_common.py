"""Pieces shared by the benchmark scripts (not a benchmark itself).

The scripts run from the repository root (``python3 benchmarks/bench_x.py``),
so this module is importable as ``_bench_common``.  Importing it also sets
``VISCOIMPACT_NUMBA=1`` unless the caller chose otherwise: the benchmarks
measure the steady state of the compiled kernels, not the dispatchers'
budget before numba is loaded (``viscoimpact._accel.enabled``);
``VISCOIMPACT_NO_NUMBA=1`` still selects the numpy path.
"""

from __future__ import annotations

import os
import subprocess

os.environ.setdefault("VISCOIMPACT_NUMBA", "1")


def git_commit():
    """Short hash of the checked-out commit, or ``"?"``."""
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, cwd=os.path.dirname(os.path.abspath(__file__))
                              ).stdout.strip()
    except OSError:  # pragma: no cover
        return "?"


def cpu_model():
    """The processor's model name and clock (``/proc/cpuinfo``), or ``"?"``: a
    ratio to a ``solve_ivp`` loop depends on the machine's Python speed as
    well as on the kernel's, so runs on different machines are told apart."""
    try:
        with open("/proc/cpuinfo") as f:
            info = dict(line.split(":", 1) for line in f if ":" in line)
    except OSError:  # pragma: no cover
        return "?"
    name = " ".join(info.get("model name\t", "?").split())
    mhz = info.get("cpu MHz\t\t", "").strip()
    return f"{name} ({mhz} MHz)" if mhz else name


def impact_events(force, dforce):
    """The events of a by-hand ``solve_ivp`` impact: F = 0 (terminal, falling),
    v = 0 (falling) and F' = 0 (falling), from ``force(y)``, ``dforce(y)``."""

    def ev_F(t, y):
        return force(y)
    ev_F.terminal = True
    ev_F.direction = -1.0

    def ev_v(t, y):
        return y[1]
    ev_v.direction = -1.0

    def ev_dF(t, y):
        return dforce(y)
    ev_dF.direction = -1.0
    return ev_F, ev_v, ev_dF
