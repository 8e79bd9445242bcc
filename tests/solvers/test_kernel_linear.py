"""The compiled general linear path (issue 17) against the numpy path.

The numpy path of :mod:`viscoimpact.solvers.linear` and
:mod:`viscoimpact.solvers.events` is the reference: with numba active, every
one of the six characteristics must agree to 1e-12 relative (and be infinite
in the same cases) over randomised parameters of every regime: Kelvin--Voigt
and Maxwell with gravity (under-, over- and critically damped), the standard
solid (cubic discriminant D > 0, D = 0 to double precision, D < 0), fluids
(kinf = 0) creeping without rebound under gravity, Prony series of 1-4
branches, both separation conventions; Prony series of 2-6 branches solved
in the kernel itself (roots, partial fractions, events: degree > 3), the cases
it hands back (nearly repeated roots), and wide rate spans, where the kernel is
held to an exact value instead (the numpy path's eigenvalues are less
accurate there).  (That the numpy path itself is right
is the business of test_impact_vs_ode.py and the other tests, which run with
the kernels active when numba is installed.)
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

import viscoimpact as vi
from viscoimpact import _accel
from viscoimpact.impact import CHARACTERISTICS

pytestmark = pytest.mark.skipif(not _accel.enabled(),
                                reason="numba not installed or VISCOIMPACT_NO_NUMBA set")

RTOL = 1e-12


@pytest.fixture(autouse=True)
def _kernels_for_every_size(monkeypatch):
    """The kernels even for the small calls here (``_accel.enabled(n)``
    would take the numpy path below its budget in a fresh process)."""
    monkeypatch.setenv("VISCOIMPACT_NUMBA", "1")


def _both(monkeypatch, model, m, v0, g, separation):
    monkeypatch.setenv("VISCOIMPACT_NO_NUMBA", "1")
    ref = vi.impact(model, m, v0, g=g, separation=separation)
    monkeypatch.setenv("VISCOIMPACT_NO_NUMBA", "0")
    got = vi.impact(model, m, v0, g=g, separation=separation)
    return ref, got


def _assert_same(ref, got):
    for q in CHARACTERISTICS:
        a = np.atleast_1d(np.asarray(getattr(ref, q), dtype=float))
        b = np.atleast_1d(np.asarray(getattr(got, q), dtype=float))
        assert not np.isnan(b).any(), q
        fin = np.isfinite(a)
        np.testing.assert_array_equal(np.isfinite(b), fin, err_msg=q)
        np.testing.assert_array_equal(a[~fin], b[~fin], err_msg=q)
        np.testing.assert_allclose(b[fin], a[fin], rtol=RTOL, atol=0, err_msg=q)


def _logu(rng, lo, hi, n):
    return np.exp(rng.uniform(np.log(lo), np.log(hi), n))


@pytest.fixture
def rng():
    return np.random.default_rng(20261217)


@pytest.mark.parametrize("separation", ["force", "overlap"])
@pytest.mark.parametrize("g", [0.0, 9.81])
def test_standard_solid_random(monkeypatch, rng, separation, g):
    n = 150
    m = _logu(rng, 1e-2, 1e1, n)
    k0 = _logu(rng, 1e3, 1e6, n)
    rho = rng.uniform(0.01, 0.99, n)
    lam = _logu(rng, 1e-3, 1e3, n)          # k0 tau^2 / m: both signs of D
    v0 = _logu(rng, 1e-3, 1e1, n)           # small v0 under gravity: no rebound
    model = vi.StandardSolid(k0, rho * k0, np.sqrt(lam * m / k0))
    ref, got = _both(monkeypatch, model, m, v0, g, separation)
    _assert_same(ref, got)
    if g:
        assert (~np.isfinite(ref.duration)).any() and np.isfinite(ref.duration).any()


def _critical_lambdas(rho):
    """lambda = 1/(tau omega0) where the discriminant of s^3 + l s^2 + s + rho l
    (the standard solid in units of omega0) vanishes: a double root (D = 0)."""
    def disc(lg):
        a, b, c = np.exp(lg), 1.0, rho * np.exp(lg)
        return 18 * a * b * c - 4 * a ** 3 * c + a * a * b * b - 4 * b ** 3 - 27 * c * c
    grid = np.linspace(-6, 6, 2001)
    d = np.array([disc(x) for x in grid])
    out = []
    for i in np.nonzero(np.sign(d[:-1]) != np.sign(d[1:]))[0]:
        out.append(np.exp(brentq(disc, grid[i], grid[i + 1], xtol=1e-300, rtol=1e-15)))
    return out


@pytest.mark.parametrize("separation", ["force", "overlap"])
def test_standard_solid_double_root(monkeypatch, separation):
    ls, rhos = [], []
    for rho in (0.02, 0.05, 0.08, 0.1):
        for lc in _critical_lambdas(rho):
            for f in (1 - 1e-9, 1.0, 1 + 1e-9):
                ls.append(lc * f)
                rhos.append(rho)
    assert len(ls) >= 6
    ls, rhos = np.array(ls), np.array(rhos)
    k0, m = 2e4, 0.3
    w0 = np.sqrt(k0 / m)
    model = vi.StandardSolid(k0, rhos * k0, 1.0 / (ls * w0))
    for g in (0.0, 9.81):
        ref, got = _both(monkeypatch, model, m, 1.2, g, separation)
        _assert_same(ref, got)


@pytest.mark.parametrize("separation", ["force", "overlap"])
def test_kelvin_voigt_and_maxwell_with_gravity(monkeypatch, rng, separation):
    n = 120
    m = _logu(rng, 1e-2, 1e1, n)
    k = _logu(rng, 1e3, 1e6, n)
    v0 = _logu(rng, 1e-3, 1e1, n)
    eta = np.concatenate([_logu(rng, 0.01, 10, n - 4), [1.0, 1.0, 1 - 1e-12, 1 + 1e-12]])
    kv = vi.KelvinVoigt(k, 2 * eta * np.sqrt(k * m))
    _assert_same(*_both(monkeypatch, kv, m, v0, 9.81, separation))
    zeta = eta
    mx = vi.Maxwell(k, np.sqrt(k * m) / (2 * zeta))
    _assert_same(*_both(monkeypatch, mx, m, v0, 9.81, separation))
    _assert_same(*_both(monkeypatch, mx, m, v0, 0.0, separation))


@pytest.mark.parametrize("nb", [1, 2, 3, 4])
@pytest.mark.parametrize("separation", ["force", "overlap"])
def test_prony_series(monkeypatch, rng, nb, separation):
    n = 60
    m = _logu(rng, 1e-2, 1e1, n)
    k0 = _logu(rng, 1e3, 1e6, n)
    rho = rng.uniform(0.05, 0.95, n)
    rho[: n // 6] = 0.0                       # fluids: kinf = 0
    w = rng.dirichlet(np.ones(nb), n)
    T = np.sqrt(m / k0)
    tau = T[:, None] * _logu(rng, 1e-2, 1e2, n * nb).reshape(n, nb)
    b = np.where(rng.uniform(size=n) < 0.3, 0.2 * np.sqrt(k0 * m), 0.0)
    k = ((1 - rho) * k0)[:, None] * w
    model = vi.Prony(rho * k0, list(k.T), list(tau.T), b=b)
    v0 = _logu(rng, 1e-2, 1e1, n)
    for g in (0.0, 9.81):
        _assert_same(*_both(monkeypatch, model, m, v0, g, separation))


def test_fused_kernel_matches_numpy(monkeypatch, rng):
    from viscoimpact.solvers._kernel_linear import characteristics_kernel
    n = 100
    m = _logu(rng, 1e-2, 1e1, n)
    k0 = _logu(rng, 1e3, 1e6, n)
    rho = rng.uniform(0.01, 0.99, n)
    tau = np.sqrt(_logu(rng, 1e-2, 1e2, n) * m / k0)
    v0 = _logu(rng, 1e-2, 1e1, n)
    for g in (0.0, 9.81):
        for sep in ("force", "overlap"):
            res = np.empty((n, 6))
            st = np.zeros(n, dtype=np.int64)
            characteristics_kernel(sep == "force", rho * k0, np.zeros(n), ((1 - rho) * k0)[:, None],
                                   tau[:, None], m, v0, np.full(n, g), res, st)
            assert not st.any()
            monkeypatch.setenv("VISCOIMPACT_NO_NUMBA", "1")
            ref = vi.impact(vi.StandardSolid(k0, rho * k0, tau), m, v0, g=g, separation=sep)
            monkeypatch.setenv("VISCOIMPACT_NO_NUMBA", "0")
            for j, q in enumerate(CHARACTERISTICS):
                a = np.asarray(getattr(ref, q))
                fin = np.isfinite(a)
                np.testing.assert_array_equal(np.isfinite(res[:, j]), fin)
                np.testing.assert_allclose(res[fin, j], a[fin], rtol=RTOL, atol=0)
    # degree > 3 (Prony, two branches): solved in the kernel too
    res = np.empty((1, 6))
    st = np.zeros(1, dtype=np.int64)
    characteristics_kernel(True, np.ones(1), np.zeros(1), np.ones((1, 2)), np.array([[1.0, 2.0]]),
                           np.ones(1), np.ones(1), np.zeros(1), res, st)
    assert st[0] == 0 and np.isfinite(res).all()


def test_dispatch_follows_the_switch(monkeypatch):
    from viscoimpact.solvers import linear
    args = (np.array([1e4]), np.array([0.0]), np.array([[2e4]]), np.array([[1e-3]]),
            np.array([0.5]), np.array([1.0]), np.array([0.0]))
    monkeypatch.setenv("VISCOIMPACT_NO_NUMBA", "1")
    assert _accel.active_path() == "numpy"
    assert type(linear.linear_solution(*args)) is linear.LinearImpactSolution
    monkeypatch.setenv("VISCOIMPACT_NO_NUMBA", "0")
    assert _accel.active_path() == "numba"
    sol = linear.linear_solution(*args)
    assert type(sol) is linear._CompiledSolution
    # the branch forces (numpy root classes made on demand) agree with the numpy solution
    monkeypatch.setenv("VISCOIMPACT_NO_NUMBA", "1")
    ref = linear.linear_solution(*args)
    t = np.array([3e-4])
    np.testing.assert_allclose(sol.branch_force(0)(t), ref.branch_force(0)(t), rtol=1e-13)
    np.testing.assert_allclose(sol.x(t), ref.x(t), rtol=1e-13)


def _prony_cases(rng, n, nb, spread):
    m = _logu(rng, 1e-2, 1e1, n)
    k0 = _logu(rng, 1e3, 1e6, n)
    rho = rng.uniform(0.05, 0.95, n)
    rho[: n // 5] = 0.0                       # fluids: kinf = 0
    w = rng.dirichlet(np.ones(nb), n)
    T = np.sqrt(m / k0)
    tau = T[:, None] * _logu(rng, 1 / spread, spread, n * nb).reshape(n, nb)
    b = np.where(rng.uniform(size=n) < 0.3, _logu(rng, 0.01, 3.0, n) * np.sqrt(k0 * m), 0.0)
    k = ((1 - rho) * k0)[:, None] * w
    v0 = _logu(rng, 1e-2, 1e1, n)
    return rho * k0, b, k, tau, m, v0


def _kernel(sep, kinf, b, k, tau, m, v0, g):
    from viscoimpact.solvers._kernel_linear import characteristics_kernel
    n = m.size
    res = np.empty((n, 6))
    st = np.zeros(n, dtype=np.int64)
    characteristics_kernel(sep == "force", kinf, b, np.ascontiguousarray(k),
                           np.ascontiguousarray(tau), m, v0, np.full(n, g), res, st)
    return res, st


@pytest.mark.parametrize("nb", [2, 3, 4, 5])
def test_prony_roots_in_the_kernel(monkeypatch, rng, nb):
    """Degree > 3: the fused kernel solves (nearly) every case itself and
    agrees with the numpy path (LAPACK roots) to 1e-12 on all six, each on its
    own scale: the restitution as a rebound velocity relative to v0, a time
    relative to max(|t|, sqrt(m/k0)).  (An early, flat force maximum makes
    t_M/t_M ill-conditioned: against 40-digit mpmath the numpy path's t_M was
    4.2e-12 off where the kernel's was 3.6e-13.)  A penetration that settles
    on the static deflection m g/kinf is held to that exact value."""
    kinf, b, k, tau, m, v0 = _prony_cases(rng, 200, nb, 1e2)
    T = np.sqrt(m / (kinf + k.sum(axis=1)))
    model = vi.Prony(kinf, list(k.T), list(tau.T), b=b)
    for g in (0.0, 9.81):
        for sep in ("force", "overlap"):
            res, st = _kernel(sep, kinf, b, k, tau, m, v0, g)
            assert np.count_nonzero(st) <= 4, np.unique(st, return_counts=True)
            ok = st == 0
            monkeypatch.setenv("VISCOIMPACT_NO_NUMBA", "1")
            ref = vi.impact(model, m, v0, g=g, separation=sep)
            monkeypatch.setenv("VISCOIMPACT_NO_NUMBA", "0")
            if g:
                assert (~np.isfinite(ref.duration)).any() and np.isfinite(ref.duration).any()
            for j, q in enumerate(CHARACTERISTICS):
                a = np.asarray(getattr(ref, q))[ok]
                fin = np.isfinite(a)
                np.testing.assert_array_equal(np.isfinite(res[ok, j]), fin, err_msg=q)
                np.testing.assert_array_equal(res[ok, j][~fin], a[~fin], err_msg=q)
                if q == "max_displacement" and g:
                    # settled on the static deflection (exact): held to it, not to
                    # the numpy path (its eigenvalues were 1.5e-12 off here)
                    st_ = (np.isinf(np.asarray(ref.time_of_max_displacement)) & (kinf > 0))[ok]
                    static = (m * g / np.where(kinf > 0, kinf, 1.0))[ok]
                    np.testing.assert_allclose(a[st_], static[st_], rtol=1e-10)
                    a = np.where(st_, static, a)
                scale = np.abs(a[fin])
                if q == "restitution":
                    scale = np.maximum(scale, 1.0)
                elif q.startswith("time"):
                    scale = np.maximum(scale, T[ok][fin])
                assert np.all(np.abs(res[ok, j][fin] - a[fin]) <= RTOL * scale), q


def test_prony_wide_spans_against_the_static_deflection():
    """Relaxation times 1e-3 .. 1e3 of the contact time under gravity, no
    rebound: the penetration settles at m g / kinf (exact).  The kernel holds
    it to 1e-14; the numpy path's eigenvalues were 1.7e-11 off here."""
    rng = np.random.default_rng(5)
    kinf, b, k, tau, m, v0 = _prony_cases(rng, 400, 3, 1e3)
    v0 = 0.01 * v0
    res, st = _kernel("force", kinf, b, k, tau, m, v0, 9.81)
    settled = (st == 0) & (kinf > 0) & np.isinf(res[:, 3])
    assert settled.sum() >= 60
    static = m * 9.81 / np.where(kinf > 0, kinf, 1.0)
    np.testing.assert_allclose(res[settled, 2], static[settled], rtol=1e-14, atol=0)
    assert np.count_nonzero(st) <= 8


def test_prony_nearly_repeated_roots_are_handed_back(monkeypatch):
    """Roots -0.2, -1, -1.0001, -3 (unit mass): the root found between the
    poles -0.5 and -1.00005 repeats one of the remaining pair to 1e-4: the
    kernel hands the case back and impact() solves it by the numpy path."""
    from viscoimpact.solvers._kernel_linear import NEAR
    roots, l1, l2 = [-0.2, -1.0, -1.0001, -3.0], 0.5, 1.00005
    c = np.poly(roots)
    S, P = l1 + l2, l1 * l2
    A = np.array([[1, 0, 0, 0], [S, 1, 1, 1], [P, S, l2, l1], [0, P, 0, 0]], float)
    beta, kinf, k1, k2 = np.linalg.solve(A, [c[1] - S, c[2] - P, c[3], c[4]])
    assert min(beta, kinf, k1, k2) > 0
    args = (np.array([kinf]), np.array([beta]), np.array([[k1, k2]]), np.array([[1 / l1, 1 / l2]]),
            np.ones(1), np.ones(1))
    res, st = _kernel("force", *args, 0.0)
    assert st[0] == NEAR
    model = vi.Prony(kinf, [k1, k2], [1 / l1, 1 / l2], b=beta)
    ref, got = _both(monkeypatch, model, 1.0, 1.0, 0.0, "force")
    # the numpy path's roots; its ExpSum's residues cancel to ~1e-4 (both
    # event searches, numpy and compiled, carry that: ~1e-11 apart)
    for q in CHARACTERISTICS:
        np.testing.assert_allclose(float(getattr(got, q)), float(getattr(ref, q)), rtol=1e-9,
                                   err_msg=q)
    assert np.isfinite(float(got.duration))


# ---------------------------------------------------------------------------
# the grid's basis carried by a rotation (where the step is the oscillation cap)
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("seed", range(6))
def test_basis_carried_by_rotation_equals_the_direct_basis(seed):
    """``_advance`` (the basis at t carried to t + h by the factors of ``_rot``)
    against ``_basis`` evaluated at each point, over 16 steps of the event
    grid's chunk: real terms, an oscillating pair, an over-damped pair and a
    critically damped one (w2 = 0), each to a few ulp of its envelope per step
    and per unit of its exponent."""
    from viscoimpact.solvers._kernel_events import _CHUNK, _advance, _basis, _rot
    rng = np.random.default_rng(seed)
    L, K = 2, 3
    mu = -np.exp(rng.uniform(np.log(1e-1), np.log(1e3), L))
    beta = np.exp(rng.uniform(np.log(1e-1), np.log(1e2), K))
    om = np.exp(rng.uniform(np.log(1e0), np.log(1e3), K))
    w2 = np.array([om[0] ** 2, -min(om[1], 0.9 * beta[1]) ** 2, 0.0])
    X = np.concatenate([mu, beta, w2, np.zeros(2 * K)])
    h = 0.1 * np.pi / om[0]                       # the oscillation cap of the pair
    t = rng.uniform(0.0, 5.0) / om[0]
    R = np.empty(L + 2 * K)
    assert _rot(h, X, R, L, K)
    B = np.empty(L + 2 * K)
    ref = np.empty(L + 2 * K)
    _basis(t, X, B, L, K)
    for _ in range(_CHUNK):
        _advance(X, R, B, L, K)
        t = t + h
        _basis(t, X, ref, L, K)
        env = np.abs(ref).copy()
        env[:L] = np.exp(mu * t)
        e = np.exp(-beta * t)
        env[L], env[L + K] = e[0], e[0] / om[0]          # C, S of the oscillating pair
        env[L + K + 2] = e[2] * t                          # S of w2 = 0 is exp(-beta t) t
        env[L + 2] = e[2]
        # both sides err by a few ulp per step and per unit of the exponent's
        # argument (the rounding of t is amplified by it)
        arg = np.concatenate([np.abs(mu) * t, (beta + np.sqrt(np.abs(w2))) * t,
                              (beta + np.sqrt(np.abs(w2))) * t])
        np.testing.assert_array_less(np.abs(B - ref), 4e-15 * (_CHUNK + arg) * env + 1e-300)


def test_the_kernel_walks_the_grid_of_the_numpy_path():
    """The grid constants are defined twice (the modules cannot import each other
    at import time): they must be the same."""
    from viscoimpact.solvers import _kernel_events as ke
    from viscoimpact.solvers import events as ev
    assert (ke._CHUNK, ke._GROWTH, ke._MAX_POINTS) == (ev._CHUNK, ev._GROWTH, ev._MAX_POINTS)


def test_the_kernel_splits_real_pairs_as_the_numpy_path():
    """The ratio beyond which a real pair becomes two linear factors is defined
    in both modules (linear imports the kernel module): it must be the same."""
    from viscoimpact.solvers import _kernel_linear as kl
    from viscoimpact.solvers import linear as li
    assert kl._SPLIT_RATIO == li._SPLIT_RATIO
