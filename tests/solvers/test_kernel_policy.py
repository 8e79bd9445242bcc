"""When the dispatchers load numba (issue 17, `viscoimpact._accel.enabled(n)`).

A process that solves a few cases (a CLI command, a scalar call) must not pay
for importing numba and loading the kernels' caches (~0.35 s idle, measured
4 s under load): below the budget the numpy path is taken and numba is not
even imported; a large call, or a process that has spent the budget on the
numpy path, loads the kernels; ``VISCOIMPACT_NUMBA=1`` forces them.  Each
check runs in a fresh interpreter (numba must not be imported yet).
"""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from viscoimpact import _accel

pytestmark = pytest.mark.skipif(not _accel.available(),
                                reason="numba not installed or VISCOIMPACT_NO_NUMBA set")

_PROBE = """
import sys
import numpy as np
import viscoimpact as vi
n = int(sys.argv[1])
for _ in range(int(sys.argv[2])):
    r = vi.impact(vi.StandardSolid(3e6, 3e5, 3.5e-4), np.full(n, 0.1), 1.0) if n > 1 else \\
        vi.impact(vi.StandardSolid(3e6, 3e5, 3.5e-4), 0.1, 1.0)
assert np.all(np.isfinite(r.duration))
print("numba" in sys.modules, vi._accel.active_path())
"""


def _probe(n, calls=1, **env):
    e = dict(os.environ)
    e.pop("VISCOIMPACT_NUMBA", None)
    e.update(env)
    p = subprocess.run([sys.executable, "-c", _PROBE, str(n), str(calls)], capture_output=True,
                       text=True, env=e, timeout=600)
    assert p.returncode == 0, p.stderr
    return p.stdout.split()[0] == "True"


def test_one_case_does_not_import_numba():
    assert not _probe(1)
    assert not _probe(100)


def test_a_large_call_or_a_long_loop_loads_the_kernels():
    assert _probe(20000)
    # a loop of scalar calls: the numpy path's estimated cost reaches the budget
    assert _probe(1, calls=int(_accel.BUDGET / 3e-3) + 5)


def test_forced_and_disabled():
    assert _probe(1, VISCOIMPACT_NUMBA="1")
    assert not _probe(20000, VISCOIMPACT_NO_NUMBA="1")
