"""The sampling-phase term of the uncertainty propagation (lab/propagation.py).

Where the samples fall inside the contact is uniform over impacts; the
energy residual (a check of the integration) depends on it through the
partial edge intervals, which neither the noise nor the edge terms describe.
The phase term re-samples the analysed contact at other phases; here it is
compared with the spread of the residual over records that are sampled at
those phases from the exact solution (``viscoimpact.impact``), not by the code
under test, with a noise far below the phase effect.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import viscoimpact as vi
from viscoimpact.lab import analysis
from viscoimpact.lab.analysis import analyze_trace

M = 0.1
G = vi.STANDARD_GRAVITY
V0 = math.sqrt(2.0 * G * 0.05)
RATE = 50e3
SPEC = vi.Specimen(2.5e-3, 0.5e-3)
NOISE = 1e-3          # N: the residual's noise part ~3e-9, its phase part ~1e-5


def _trace(model, phase, seed=0):
    res = vi.impact(model, M, V0, g=G)
    tc = float(res.duration)
    pre = 1.5e-3
    n = int(math.ceil((pre + 1.0 / RATE + 3 * tc) * RATE)) + 1
    t = np.arange(n) / RATE
    tau = t - pre - phase / RATE
    F = np.zeros(n)
    F[tau >= 0] = res.force(tau[tau >= 0])
    return t, F + 15.0 + NOISE * np.random.default_rng(seed).standard_normal(n)


def _residuals_over_phases(model, n_phase):
    class _Zero(dict):
        def __missing__(self, key):
            return 0.0
    mp = pytest.MonkeyPatch()
    mp.setattr(analysis, "propagate", lambda *a, **k: (_Zero(), {}, _Zero()))
    try:
        return np.array([analyze_trace(*_trace(model, (j + 0.5) / n_phase), "force", M, v0=V0,
                                       specimen=SPEC).energy_residual
                         for j in range(n_phase)])
    finally:
        mp.undo()


@pytest.mark.parametrize("model", [vi.Maxwell(3e6, 1500.0), vi.StandardSolid(3e6, 3e5, 3.5e-4)],
                         ids=["maxwell", "standard-solid"])
def test_phase_term_is_the_spread_of_the_energy_residual_over_the_phase(model):
    """Ramp onsets: the residual moves by ~3e-5 of E0 with the phase (the work
    over a partial edge interval, a cubic, by a trapezoid); the stated term is
    its standard deviation over the phases (measured for the records analysed
    here at phases 0.3 and 0.7: 1.07 and 1.00 of it for the Maxwell impact,
    1.20 and 1.03 for the standard solid; a term a factor 2 off fails)."""
    observed = float(np.std(_residuals_over_phases(model, 40)))
    assert observed > 5e-6                       # the effect is there
    for phase in (0.3, 0.7):
        a = analyze_trace(*_trace(model, phase), "force", M, v0=V0, specimen=SPEC,
                          mc_samples=8)
        term = a.uncertainty_budget["integration"]["energy_residual"]
        assert 0.7 * observed < term < 1.45 * observed, (phase, term, observed)
        # the noise is negligible here: the residual's uncertainty is the phase's
        assert a.uncertainty["energy_residual"] == pytest.approx(term, rel=0.05)
        # which its edge terms no longer count a second time
        assert a.uncertainty_budget["start_edge"]["energy_residual"] == 0.0
        assert a.uncertainty_budget["end_edge"]["energy_residual"] == 0.0


def test_with_a_force_step_the_phase_term_is_the_energy_residuals_only():
    """A Kelvin--Voigt force steps at contact: the step is placed in the middle
    of its sampling interval, so where the samples fall is where the edge lies,
    which the start edge term (dt/sqrt(12) times the derivative) holds for every
    other quantity; only the energy residual takes the phase term."""
    a = analyze_trace(*_trace(vi.KelvinVoigt(2e6, 150.0), 0.4), "force", M, v0=V0,
                      specimen=SPEC, mc_samples=8)
    assert a.start_edge == "step"
    integ = a.uncertainty_budget["integration"]
    assert integ["energy_residual"] > 1e-6
    assert integ["time_of_max_force"] == 0.0 and integ["duration"] == 0.0
    assert a.uncertainty_budget["start_edge"]["time_of_max_force"] > 0.2 / RATE / math.sqrt(12)
