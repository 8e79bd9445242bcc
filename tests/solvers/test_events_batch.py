"""The event search of the general linear path solves a batch as it solves
each of its cases alone.

Found by helper h17 (issue 17) while holding the Prony kernel to the numpy
path: two 6-branch Prony layers without rebound (``separation="overlap"``),
solved together on the numpy path, raised "the contact history underflows"
while each alone was solved; with the kernels loaded the same call flooded
overflow warnings.  Cause: the search that follows an underflowing envelope
multiplies the target by ``exp(gamma t)`` (``ExpSum.shifted``), and shifted
the padding terms of zero weight too (a case with fewer distinct exponents
than another in the batch), which then overflowed to ``inf * 0 = nan``.
Independent check: the maximum force of each case against the solve_ivp
DOP853 reference of tests/reference.py.
"""

import warnings

import numpy as np
import pytest

import viscoimpact as vi
from reference import Case, reference_impact

#: (kinf, b, k[i], tau[i], m, v0) of the two cases (the nb = 6 draw of
#: tests/solvers/test_kernel_linear.py's _prony_cases with seed 20261217, cases 38, 40)
CASES = [
    (0.0, 0.0, [509.6393310307122, 1164.9650286020837, 60.90839443451514, 1739.8581693079718,
                1680.3341774826436, 605.8089545093],
     [0.0004244616349009015, 0.0006531732088364208, 0.20730771520805405, 0.04288305992150686,
      0.0005916787113418231, 0.004403874474298534], 3.2166215583448365, 2.186539398109534),
    (194.7389290695158, 11.782356435120859,
     [33.385172216869925, 536.914277004294, 6.132252428656555, 30.9780826958712,
      18.73954020387168, 179.36420489543838],
     [0.019476412891539525, 0.00037956425496040407, 0.6085821391252174, 0.008759130242183357,
      0.3578412838961644, 0.0005479754715637967], 0.1313724052383127, 0.08107814203557033),
]


def _batch(cases):
    kinf, b, k, tau, m, v0 = (np.array([c[j] for c in cases]) for j in range(6))
    model = vi.Prony(kinf, [k[:, j] for j in range(k.shape[1])],
                     [tau[:, j] for j in range(k.shape[1])], b=b)
    return vi.impact(model, m, v0, separation="overlap")


@pytest.mark.parametrize("path", ["numpy", "kernels"])
def test_a_batch_is_solved_as_each_case_alone(monkeypatch, path):
    if path == "numpy":
        monkeypatch.setenv("VISCOIMPACT_NO_NUMBA", "1")
    else:
        pytest.importorskip("numba")
        monkeypatch.setenv("VISCOIMPACT_NUMBA", "1")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        both = _batch(CASES)
        alone = [_batch([c]) for c in CASES]
    for i, one in enumerate(alone):
        for q in ("duration", "restitution", "max_force", "time_of_max_force",
                  "max_displacement", "time_of_max_displacement"):
            a, b = np.asarray(getattr(both, q))[i], np.asarray(getattr(one, q))[0]
            assert a == b or abs(a - b) <= 1e-12 * abs(b), (i, q, a, b)
    assert not np.any(both.rebound)


def test_the_batch_against_the_reference():
    """No rebound for either; F_M (reached during the impact) as solve_ivp gives it."""
    both = _batch(CASES)
    for i, c in enumerate(CASES):
        ref = reference_impact(Case(*c[:4], c[4], c[5]), separation="overlap")
        assert not ref["rebound"]
        assert np.isinf(np.asarray(both.duration)[i])
        assert np.asarray(both.max_force)[i] == pytest.approx(ref["max_force"], rel=1e-8)
