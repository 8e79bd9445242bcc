"""Regression tests of bugs found in the exact core (each names its finder)."""

import math
import warnings

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import viscoimpact as vi


def _ref_tc(kinf, k, tau, b, m, v0, g):
    """Independent stiff integration (Radau) of the Prony impact: (t_c, e*)."""
    k, tau = np.asarray(k, float), np.asarray(tau, float)

    def f(t, y):
        F = kinf * y[0] + b * y[1] + y[2:].sum()
        return np.r_[y[1], g - F / m, k * y[1] - y[2:] / tau]

    def ev(t, y):
        return kinf * y[0] + b * y[1] + y[2:].sum()
    ev.terminal, ev.direction = True, -1
    s = solve_ivp(f, (1e-13, 1.0), np.r_[0.0, v0, np.zeros(k.size)], method="Radau",
                  rtol=1e-11, atol=1e-15, events=ev)
    return s.t_events[0][0], -s.y_events[0][0][1]


def test_stiff_many_branch_prony_does_not_overflow():
    """20 branches with tau from 1e-8 to 0.1 s: the partial-fraction products
    overflowed (found by the relaxation engineer's Prony-fit route)."""
    tau = np.geomspace(1e-8, 0.1, 20)
    k = np.full(20, 3e3)
    kinf, m, v0, g = 1e4, 0.1, 1.0, 9.81
    r = vi.impact(vi.Prony(kinf, list(k), list(tau)), m, v0, g=g)
    tc, e = _ref_tc(kinf, k, tau, 0.0, m, v0, g)
    assert abs(r.duration - tc) <= 1e-8 * tc
    assert abs(r.restitution - e) <= 1e-7 * e


def test_mixed_structures_in_one_array():
    """kinf = 0 and kinf > 0 cases in one call: zero-coefficient padding terms
    were taken for the slowest mode (found by tests/test_vectorised.py)."""
    kinf = np.array([0.0, 200.0])
    r = vi.impact(vi.Prony(kinf, [900.0, 50.0], [0.01, 0.001]), 0.9, 1.1)
    for i in range(2):
        s = vi.impact(vi.Prony(kinf[i], [900.0, 50.0], [0.01, 0.001]), 0.9, 1.1)
        assert r.duration[i] == s.duration or (math.isinf(r.duration[i]) and
                                              math.isinf(s.duration))
        assert abs(r.max_force[i] - s.max_force) <= 1e-14 * s.max_force


def test_energy_of_a_lightly_damped_plastic_impact():
    """No rebound, slowly decaying oscillation: the energy quadrature ran out of
    panels (found by the long hypothesis profile of tests/test_properties.py)."""
    r = vi.impact(vi.StandardSolid(1000.0, 875.0, 0.177828), 1.0, 0.109375, g=9.81)
    assert not r.rebound
    assert abs(r.energy.residual) <= 1e-9


def test_nonlinear_case_with_far_apart_time_scales_is_an_error_not_a_hang():
    """Found by the fit entry of the fuzzer (input 1177 of seed 11): a fit of
    power-law-damped with a mismatched mass wandered to K ~ 5e-16 N/m^n under
    C ~ 1e8; the integration of that impact ran for hours.  A bounded amount of
    work now ends in a RuntimeError that says why."""
    from viscoimpact.models import nonlinear as NL
    mdl = NL.PowerLawDamped(4.970704166833726e-16, 98246660.36768271, 0.9920519340773554,
                            0.9706097669804161)
    # no warning escapes before the error (overflow in the force law and in
    # scipy's steps did, on both paths)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(RuntimeError, match="outside the supported domain"):
            vi.impact(mdl, 1.0, 1.0, g=9.80665)    # (before: no return for hours)
    # a normal case of the same family is far from the bound
    r = vi.impact(NL.PowerLawDamped(1e7, 1e3, 1.5, 0.25), 0.1, 1.0, g=9.81)
    assert r.rebound and 0 < r.restitution < 1
