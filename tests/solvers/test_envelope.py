"""solvers/envelope: the supremum and the positivity of a history whose one
oscillation is far faster than the rest, against the closed-form maximum of
the envelope (the integration tests are in tests/test_audit_regressions.py)."""

import math

import numpy as np
import pytest

from viscoimpact.solvers.envelope import envelope_positive, envelope_sup
from viscoimpact.solvers.expsum import ExpSum


def _history(c0, a, mu, P, beta, w):
    """c0 + a e^{mu t} + e^{-beta t} P cos(w t), one case."""
    one = lambda v: np.array([[float(v)]])            # noqa: E731
    return ExpSum(np.array([float(c0)]), np.zeros(1), one(mu), one(a), one(beta),
                  one(w * w), one(P), np.zeros((1, 1)))


def test_supremum_is_the_maximum_of_the_envelope():
    """U = 1 - 0.5 e^{-1e-10 t} + e^{-1e-11 t}: U' = 0 at t* = ln 5 / 9e-11,
    ~3e9 periods of the swing (w = 1 rad/s) on; the supremum is U(t*) and its
    time a peak of the swing (cos = 1) within half a period of t*."""
    y = _history(1.0, -0.5, -1e-10, 1.0, 1e-11, 1.0)
    ok, sup, ts = envelope_sup(y, np.zeros(1))
    t_star = math.log(5.0) / 9e-11
    U = 1 - 0.5 * math.exp(-1e-10 * t_star) + math.exp(-1e-11 * t_star)
    assert ok[0] and float(sup[0]) == pytest.approx(U, rel=1e-13)
    assert abs(float(ts[0]) - t_star) <= math.pi
    assert math.cos(float(ts[0])) == pytest.approx(1.0, abs=1e-6)


def test_not_settled_without_a_fast_oscillation():
    """w only 1e6 times the other rates: not this module's case."""
    y = _history(1.0, -0.5, -1e-6, 1.0, 1e-7, 1.0)
    ok, sup, _ = envelope_sup(y, np.zeros(1))
    assert not ok[0] and np.isnan(sup[0])


@pytest.mark.parametrize("a, positive", [(-0.5, False), (0.5, True)])
def test_positive_from_the_lower_envelope(a, positive):
    """L = 1 + a e^{-1e-10 t} - e^{-1e-11 t}: with a = 0.5 its minimum is
    1 - e^{-0.1788} + 0.5 e^{-1.788} > 0 (t* = ln 5 / 9e-11); with a = -0.5 it
    starts at -0.5: the swing dips below zero."""
    y = _history(1.0, a, -1e-10, 1.0, 1e-11, 1.0)
    assert bool(envelope_positive(y, np.zeros(1), np.array([1e-14]))[0]) is positive
