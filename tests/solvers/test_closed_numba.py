"""The compiled loops of the Kelvin--Voigt and Maxwell closed forms
(``solvers.closed._kv_loop``, ``_mx_loop``, behind the accelerator) against
the numpy blocks, the reference they are held to: <= 1e-12 relative on all
six characteristics (the same operations and the same C library: identical
values on this machine), over every regime and the special points; the
result check they make as they go; ``VISCOIMPACT_NO_NUMBA=1`` restores the
numpy blocks.  The numpy blocks themselves are validated by
``tests/solvers/test_closed_fast.py`` (reference integration, 40 digits)."""

from __future__ import annotations

import sys

import numpy as np
import pytest

import viscoimpact as vi
from viscoimpact import _accel
from viscoimpact.solvers import closed

pytest.importorskip("numba")
if not _accel.enabled():
    pytest.skip("the accelerator is disabled (VISCOIMPACT_NO_NUMBA)", allow_module_level=True)
QUANTS = closed.QUANTITIES


@pytest.fixture(autouse=True)
def _kernels_for_every_size(monkeypatch):
    """The compiled loops even for small calls (``_accel.enabled(n)`` takes
    the numpy path below its budget while numba is not loaded)."""
    monkeypatch.setenv("VISCOIMPACT_NUMBA", "1")
imp = sys.modules["viscoimpact.impact"]


def _cases(model, seed, n=20000):
    rng = np.random.default_rng(seed)
    k = 10 ** rng.uniform(2, 8, n)
    m = 10 ** rng.uniform(-3, 1, n)
    v0 = 10 ** rng.uniform(-1, 1, n)
    ratio = np.concatenate([10 ** rng.uniform(-3, 3, n - 9),
                            [1.0, 0.5, 1 - 1e-9, 1 + 1e-9, 1 - 1e-4, 1 + 1e-4, 0.26493, 2.0,
                             1e-3]])
    sq = np.sqrt(k * m)
    b = 2 * ratio * sq if model == "kelvin_voigt" else sq / (2 * ratio)
    return k, b, m, v0


def _numpy(kind, k, b, m, v0, monkeypatch):
    with monkeypatch.context() as mp:
        mp.setenv("VISCOIMPACT_NO_NUMBA", "1")
        out = {q: np.empty(k.size) for q in QUANTS}
        assert closed.fused_into(kind, k, b, m, v0, out) is False
    return out


@pytest.mark.parametrize("scalar", [False, True], ids=["arrays", "scalar m, v0"])
@pytest.mark.parametrize("kind", ["kelvin_voigt", "maxwell"])
def test_compiled_loop_equals_the_numpy_blocks(kind, scalar, monkeypatch):
    k, b, m, v0 = _cases(kind, 3 if kind == "maxwell" else 4)
    if scalar:
        m, v0 = 0.37, 1.9
    ref = _numpy(kind, k, b, m, v0, monkeypatch)
    out = {q: np.empty(k.size) for q in QUANTS}
    rb = np.empty(k.size, dtype=bool)
    assert closed.fused_into(kind, k, b, m, v0, out, rb) is True
    for q in QUANTS:
        a, r = out[q], ref[q]
        same = (a == r) | (np.isinf(a) & np.isinf(r))
        with np.errstate(invalid="ignore", divide="ignore"):
            rel = np.where(same, 0.0, np.abs(a - r) / np.abs(r))
        assert np.max(rel) <= 1e-12, (q, np.max(rel))
        # same operations, same libm: identical here (reported, not required)
        assert np.mean(same) > 0.999, q
    np.testing.assert_array_equal(rb, np.isfinite(ref["duration"]))
    if kind == "maxwell":
        assert rb.any() and not rb.all()


@pytest.mark.parametrize("kind", ["kelvin_voigt", "maxwell"])
def test_compiled_loop_flags_values_beyond_the_double_range(kind):
    """F_M beyond the double range: the loop reports that its values do not
    pass, and impact() raises the overflow error naming the inputs."""
    k = np.array([1e6, 1e6, 1e6])
    b = np.array([100.0, 100.0, 900.0])
    v0 = np.array([1.0, 1e308, 1.0])
    out = {q: np.empty(3) for q in QUANTS}
    assert closed.fused_into(kind, k, b, 0.1, v0, out) is False
    model = vi.KelvinVoigt(k, b) if kind == "kelvin_voigt" else vi.Maxwell(k, b)
    with pytest.raises(ValueError, match="(max_force|max_displacement) is not representable"):
        vi.impact(model, 0.1, v0)


def test_impact_and_sweep_are_the_same_with_and_without_the_accelerator(monkeypatch):
    grid = dict(k=np.geomspace(1e4, 1e7, 90), b=np.geomspace(1.0, 3e3, 70))
    for cls in (vi.KelvinVoigt, vi.Maxwell):
        fast = vi.sweep(cls, grid=grid, fixed=dict(m=0.2, v0=1.5), chunk_size=1000)
        one = vi.impact(cls(grid["k"][:, None], grid["b"][None, :]), 0.2, 1.5)
        with monkeypatch.context() as mp:
            mp.setenv("VISCOIMPACT_NO_NUMBA", "1")
            slow = vi.sweep(cls, grid=grid, fixed=dict(m=0.2, v0=1.5), chunk_size=1000)
        for q in sys.modules["viscoimpact.sweep"].OUTPUTS:
            np.testing.assert_allclose(fast[q], slow[q], rtol=1e-12, atol=0)
            np.testing.assert_array_equal(fast[q], getattr(one, q))
        assert fast["rebound"].dtype == bool
