"""Where the event search starts its grid (``events._proven_start``, issue 17).

The grid starts at ``1e-2/scale`` or, where bounds of the derivatives prove
that no event can come before a later time, at that time.  Independent
checks, on random Prony layers of every kind (fluids, a parallel dashpot,
relaxation times spread over four decades, with and without gravity, both
separation conventions): the histories, evaluated on a dense grid of
``(0, t_start]``, keep the signs the proof claims (no crossing of the target,
no zero of ``v`` or ``F'``); the events the search then finds all come after
``t_start``; and the compiled port starts where the numpy path starts.
"""

import numpy as np
import pytest

from viscoimpact.solvers import events
from viscoimpact.solvers.linear import LinearImpactSolution

from test_kernel_linear import _prony_cases


def _histories(seed, nb, g, n=300):
    kinf, b, k, tau, m, v0 = _prony_cases(np.random.default_rng(seed), n, nb, 1e2)
    sol = LinearImpactSolution(kinf, b, k, tau, m, v0, np.full(n, g))
    x = sol.x
    v = x.derivative()
    F = sol.force()
    return x, v, v.derivative(), F, F.derivative(), F.derivative(2)


def _start(sep, x, v, a, F, dF, ddF):
    tg, dtg = (F, dF) if sep == "force" else (x, v)
    scale = np.maximum(x.fastest_rate(), F.fastest_rate())
    t0 = 1e-2 / np.where(scale > 0, scale, 1.0)
    rtol = np.full(x.n, events._EPS64)
    return t0, events._proven_start(t0, tg, dtg, x, v, a, dF, ddF, rtol), (tg, dtg)


@pytest.mark.parametrize("g", [0.0, 9.81])
@pytest.mark.parametrize("sep", ["force", "overlap"])
@pytest.mark.parametrize("nb", [1, 3])
def test_no_event_comes_before_the_start(sep, nb, g):
    x, v, a, F, dF, ddF = _histories(20261218 + nb, nb, g)
    t0, ts, (tg, dtg) = _start(sep, x, v, a, F, dF, ddF)
    later = ts > t0
    # the proof applies to most cases, and moves the start by a large factor
    assert later.mean() > 0.8
    assert np.median(ts[later] / t0[later]) > 5.0
    # dense grid of (0, ts]: linear and logarithmic
    u = np.r_[np.linspace(0.0, 1.0, 801)[1:], np.geomspace(1e-6, 1.0, 400)]
    T = ts[:, None] * u[None, :]
    z = np.zeros(x.n)
    y = tg(T)
    size0 = np.abs(tg.c0) + tg.transient_bound(z)
    # no crossing: the target never goes below its round-off
    assert np.all(y[later] > -1e-12 * size0[later, None])
    # where it starts at zero it is positive at once; where it starts positive
    # it stays so
    assert np.all(y[later][:, 400:] > 0)
    for h in (v, dF):
        h0 = h(z)
        vals = h(T)
        shown = later & (np.abs(h0) > 1e-12 * (np.abs(h.c0) + h.transient_bound(z)))
        assert np.all(np.sign(vals[shown]) == np.sign(h0[shown])[:, None])
    # the events found by the search all come after the start
    ev = events._find_events_numpy(tg, dtg, x, v, F, dF, ddF)
    for key in ("t_c", "t_m", "t_M"):
        t = ev[key]
        pos = later & np.isfinite(t) & (t > 0)
        assert np.all(t[pos] > ts[pos])


@pytest.mark.parametrize("sep", ["force", "overlap"])
def test_the_compiled_search_starts_where_the_numpy_path_starts(sep):
    pytest.importorskip("numba")
    from viscoimpact.solvers import _kernel_events as ke
    x, v, a, F, dF, ddF = _histories(777, 2, 9.81, n=200)
    t0, ts, _ = _start(sep, x, v, a, F, dF, ddF)
    L, K = x.mu.shape[1], x.beta.shape[1]
    H = np.empty((6, 2 + L + 2 * K))
    X = np.empty(L + 4 * K)
    B = np.empty(L + 2 * K)
    tg = ke._F if sep == "force" else ke._X
    for i in range(x.n):
        ke.load_case(i, x.mu, x.beta, x.w2, x.c0, x.c1, x.a, x.P, x.Q,
                     F.c0, F.c1, F.a, F.P, F.Q, H, X, L, K)
        ke._basis(0.0, X, B, L, K)
        got = ke._proven_start(t0[i], tg, H, X, B, L, K)
        assert got == pytest.approx(ts[i], rel=1e-13)


def test_a_growing_term_keeps_the_old_start():
    """The bounds assume decaying terms: with a positive real exponent the
    start is ``t0``."""
    x, v, a, F, dF, ddF = _histories(5, 1, 0.0, n=20)
    grow = x.take(np.arange(x.n))
    grow.mu = np.abs(grow.mu)
    vg, Fg = grow.derivative(), F
    t0, ts, _ = _start("overlap", grow, vg, vg.derivative(), Fg, dF, ddF)
    assert np.array_equal(ts, t0)
