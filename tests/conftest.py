"""Shared machinery of the validation suite.

* :func:`run_references` evaluates :func:`reference.reference_impact` for many
  cases, in parallel worker processes, with a per-session cache;
* the ``*_family`` generators build the randomised parameter sets (fixed seeds)
  that span every regime of every model;
* :func:`library_characteristics` evaluates :func:`viscoimpact.impact` for a
  whole family in vectorised calls (grouped by model kind);
* :func:`compare` measures library against reference with the conventions of
  the acceptance criteria.
"""

from __future__ import annotations

import math
import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor

import numpy as np
from hypothesis import HealthCheck, settings

from reference import QUANTITIES, Case, _Dimensionless, reference_impact

# Hypothesis profiles, in one place and loaded before any test module is
# imported (a module-level @settings(...) inherits from the loaded profile):
# CI runs "ci" (derandomised, bounded); HYPOTHESIS_PROFILE=long searches longer.
settings.register_profile("ci", derandomize=True, max_examples=40, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("long", max_examples=2000, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

G = 9.81
TIME_QUANTITIES = ("duration", "time_of_max_displacement", "time_of_max_force")

# ---------------------------------------------------------------------------
# reference evaluation: parallel, cached
# ---------------------------------------------------------------------------
_CACHE: dict = {}
_POOL = None


def _key(case, separation):
    return (case.kinf, case.b, case.k, case.tau, case.m, case.v0, case.g, separation)


def _ref_job(args):
    case, separation = args
    r = reference_impact(case, separation)
    return {k: v for k, v in r.items() if not k.startswith("_")}


def run_both(cases, separation):
    """``(library, reference)`` result lists: the references are computed in the
    worker processes while the library is evaluated case by case (scalar
    calls) in this one."""
    todo = [c for c in cases if _key(c, separation) not in _CACHE]
    pool = _pool()
    futs = [pool.submit(_ref_job, (c, separation)) for c in todo] if pool else None
    libs = [library_characteristics([c], separation)[0] for c in cases]
    if todo:
        results = [f.result() for f in futs] if pool else [_ref_job((c, separation))
                                                            for c in todo]
        for c, r in zip(todo, results):
            _CACHE[_key(c, separation)] = r
    return libs, [_CACHE[_key(c, separation)] for c in cases]


def _pool():
    """Two worker processes for the references -- none in a pytest-xdist worker
    (``-n``): the xdist workers already occupy the cores, and forking a process
    that runs execnet's threads risks a deadlock."""
    global _POOL
    if _POOL is None:
        n = 1 if os.environ.get("PYTEST_XDIST_WORKER") else min(2, os.cpu_count() or 1)
        if n > 1:
            _POOL = ProcessPoolExecutor(n, mp_context=multiprocessing.get_context("fork"))
        else:
            _POOL = False
    return _POOL


def run_references(cases, separation):
    """Reference results (dicts, without the dense solution) for ``cases``."""
    todo = [c for c in cases if _key(c, separation) not in _CACHE]
    if todo:
        pool = _pool()
        jobs = [(c, separation) for c in todo]
        results = (list(pool.map(_ref_job, jobs, chunksize=1)) if pool
                   else [_ref_job(j) for j in jobs])
        for c, r in zip(todo, results):
            _CACHE[_key(c, separation)] = r
    return [_CACHE[_key(c, separation)] for c in cases]


def pytest_sessionfinish(session, exitstatus):
    global _POOL
    if _POOL:
        _POOL.shutdown(wait=True)
    _POOL = None


# ---------------------------------------------------------------------------
# case families
# ---------------------------------------------------------------------------
def loguniform(rng, lo, hi, size=None):
    return np.exp(rng.uniform(np.log(lo), np.log(hi), size))


def _mass_speed(rng):
    return float(loguniform(rng, 0.05, 5.0)), float(loguniform(rng, 0.2, 3.0))


def _speed_for(rng, omega0, g, eps0):
    """v0 giving eps0 = g/(omega0 v0) with gravity; random otherwise."""
    if g:
        return G / (omega0 * eps0)
    return float(loguniform(rng, 0.2, 3.0))


def _eps0_values(rng, n):
    """Half small (rebound, first-order regime of §7-8), half large (plastic
    impact, no rebound)."""
    small = loguniform(rng, 0.01, 0.5, n - n // 2)
    large = loguniform(rng, 1.5, 20.0, n // 2)
    return np.concatenate([small, large])


def kv_case(eta, m, omega0, v0, g=0.0, **extra):
    k = m * omega0 ** 2
    b = 2.0 * eta * math.sqrt(k * m)
    return Case(k, b, (), (), m, v0, g, label="kv",
                extra=dict(kind="kv", k=k, b=b, eta=eta, **extra))


def maxwell_case(zeta, m, omega0, v0, g=0.0, **extra):
    k = m * omega0 ** 2
    b = math.sqrt(k * m) / (2.0 * zeta)
    return Case(0.0, 0.0, (k,), (b / k,), m, v0, g, label="maxwell",
                extra=dict(kind="maxwell", k=k, b=b, zeta=zeta, **extra))


def sls_case(rho, Lam, m, omega0, v0, g=0.0, **extra):
    """Standard solid from the dimensionless rho = kinf/k0, Lambda = k0 tau^2/m."""
    k0 = m * omega0 ** 2
    kinf = rho * k0
    tau = math.sqrt(Lam * m / k0)
    return Case(kinf, 0.0, (k0 - kinf,), (tau,), m, v0, g, label="sls",
                extra=dict(kind="sls", k0=k0, kinf=kinf, tau=tau, rho=rho, Lambda=Lam,
                           D=sls_discriminant(rho, Lam), **extra))


def prony_case(kinf, k, tau, b, m, v0, g=0.0, **extra):
    return Case(kinf, b, tuple(k), tuple(tau), m, v0, g, label="prony",
                extra=dict(kind="prony", kinf=kinf, k=list(k), tau=list(tau), b=b, **extra))


def sls_discriminant(rho, Lam):
    """D of Eq. (3.16): D > 0 one real root and a complex pair, D < 0 three real."""
    return 4 * Lam * (Lam ** 2 + rho) - Lam ** 2 * (1 + 18 * rho - 27 * rho ** 2)


def sls_D_zero(rho):
    """The two Lambda > 0 where D(rho, Lambda) = 0 (exist for rho < 1/9)."""
    p = 1 + 18 * rho - 27 * rho ** 2
    disc = p * p - 64 * rho
    if disc < 0:
        return ()
    r = math.sqrt(disc)
    # 4 L^2 - p L + 4 rho = 0; the small root by the product 4 rho/4 = rho
    big = (p + r) / 8.0
    return (rho / big, big)


def slow_rate(case):
    """Slowest transient decay rate in units of omega0 = sqrt(k0/m)."""
    return float(_Dimensionless(case).rates().min())


def kv_family(seed, n, g=0.0, eta_max=10.0, specials=()):
    rng = np.random.default_rng(seed)
    etas = list(loguniform(rng, 0.01, eta_max, n)) + list(specials)
    eps = _eps0_values(rng, len(etas)) if g else [None] * len(etas)
    rng.shuffle(eps) if g else None
    out = []
    for eta, e0 in zip(etas, eps):
        m, _ = _mass_speed(rng)
        omega0 = float(loguniform(rng, 5.0, 500.0))
        v0 = _speed_for(rng, omega0, g, e0)
        out.append(kv_case(float(eta), m, omega0, v0, g))
    return out


def maxwell_family(seed, n, g=0.0, zeta_max=4.0, specials=()):
    rng = np.random.default_rng(seed)
    n_under = n - n // 3
    zetas = (list(rng.uniform(0.02, 0.98, n_under))
             + list(rng.uniform(1.0, zeta_max, n // 3)) + list(specials))
    eps = _eps0_values(rng, len(zetas)) if g else [None] * len(zetas)
    rng.shuffle(eps) if g else None
    out = []
    for z, e0 in zip(zetas, eps):
        m, _ = _mass_speed(rng)
        omega0 = float(loguniform(rng, 5.0, 500.0))
        v0 = _speed_for(rng, omega0, g, e0)
        out.append(maxwell_case(float(z), m, omega0, v0, g))
    return out


def sls_family(seed, n, g=0.0, wide=True):
    """Standard solids: D > 0 over a wide (rho, Lambda) range and D < 0 (three
    real roots: rho < 1/9 and Lambda between the two roots of D = 0).

    ``wide``: rho down to 1e-4 and up to 1 - 1e-4.  Without it rho is kept in
    [0.05, 0.95] (D < 0: [0.02, 0.105]) and Lambda <= 10: near rho = 0 or 1 a
    no-rebound case (gravity, overlap) relaxes on a time scale ~ 1/rho or
    1/(1 - rho) times longer than the impact, which the explicit reference
    integrator at rtol 1e-12 cannot follow within the time budget.
    """
    rng = np.random.default_rng(seed)
    out = []
    n_pos = n - n // 3
    for i in range(n_pos):
        if wide:
            u = i % 3
            rho = (float(loguniform(rng, 1e-4, 0.1)) if u == 0 else
                   float(rng.uniform(0.1, 0.9)) if u == 1 else
                   1.0 - float(loguniform(rng, 1e-4, 0.1)))
            Lam = float(loguniform(rng, 0.01, 100.0))
        else:
            rho = float(rng.uniform(0.05, 0.95))
            Lam = float(loguniform(rng, 0.02, 10.0))
        out.append((rho, Lam))
    for _ in range(n // 3):
        rho = float(loguniform(rng, 1e-4 if wide else 0.02, 0.105))
        lo, hi = sls_D_zero(rho)
        Lam = float(loguniform(rng, lo, hi))
        out.append((rho, Lam))
    eps = _eps0_values(rng, len(out)) if g else [None] * len(out)
    rng.shuffle(eps) if g else None
    cases = []
    for (rho, Lam), e0 in zip(out, eps):
        m, _ = _mass_speed(rng)
        omega0 = float(loguniform(rng, 5.0, 500.0))
        v0 = _speed_for(rng, omega0, g, e0)
        cases.append(sls_case(rho, Lam, m, omega0, v0, g))
    return cases


def prony_family(seed, n, g=0.0, min_slow=0.0):
    """Prony series with 1-4 branches, with and without a dashpot, some with
    kinf = 0.  Branch times tau_i omega0 in [0.05, 5], stiffness shares from a
    Dirichlet draw.  ``min_slow`` rejects cases whose slowest transient decays
    slower than ``min_slow * omega0`` (their tail would make the reference
    integration very long; used for the no-rebound prone families)."""
    rng = np.random.default_rng(seed)
    cases = []
    i = 0
    while len(cases) < n:
        i += 1
        nb = 1 + (len(cases) % 4)
        m, _ = _mass_speed(rng)
        omega0 = float(loguniform(rng, 5.0, 500.0))
        k0 = m * omega0 ** 2
        kinf_share = 0.0 if len(cases) % 3 == 0 else float(rng.uniform(0.05, 0.9))
        shares = rng.dirichlet(np.ones(nb)) * (1.0 - kinf_share)
        k = [float(s * k0) for s in shares]
        tau = [float(t) / omega0 for t in loguniform(rng, 0.05, 5.0, nb)]
        b = 0.0 if (len(cases) // 2) % 2 == 0 else \
            2.0 * float(loguniform(rng, 0.02, 1.0)) * math.sqrt(k0 * m)
        e0 = (float(loguniform(rng, 0.01, 0.5)) if rng.uniform() < 0.5
              else float(loguniform(rng, 1.5, 20.0))) if g else None
        v0 = _speed_for(rng, omega0, g, e0)
        c = prony_case(kinf_share * k0, k, tau, b, m, v0, g)
        if min_slow and slow_rate(c) < min_slow:
            continue
        cases.append(c)
    return cases


# ---------------------------------------------------------------------------
# the library, vectorised over a family
# ---------------------------------------------------------------------------
def library_model(kind, p):
    import viscoimpact as vi
    if kind == "kv":
        return vi.KelvinVoigt(p["k"], p["b"])
    if kind == "maxwell":
        return vi.Maxwell(p["k"], p["b"])
    if kind == "sls":
        return vi.StandardSolid(p["k0"], p["kinf"], p["tau"])
    if kind == "prony":
        return vi.Prony(p["kinf"], p["k"], p["tau"], b=p["b"])
    raise KeyError(kind)


def library_characteristics(cases, separation):
    """The library's six quantities and ``rebound`` for every case (dicts),
    evaluated in one vectorised :func:`viscoimpact.impact` call per model kind
    and branch count (regimes mixed within each call)."""
    import viscoimpact as vi
    out = [None] * len(cases)
    groups = {}
    for i, c in enumerate(cases):
        groups.setdefault((c.extra["kind"], len(c.k)), []).append(i)
    for (kind, nb), idx in groups.items():
        cs = [cases[i] for i in idx]
        arr = lambda name: np.array([c.extra[name] for c in cs])  # noqa: E731
        if kind == "kv":
            p = dict(k=arr("k"), b=arr("b"))
        elif kind == "maxwell":
            p = dict(k=arr("k"), b=arr("b"))
        elif kind == "sls":
            p = dict(k0=arr("k0"), kinf=arr("kinf"), tau=arr("tau"))
        else:
            p = dict(kinf=arr("kinf"), b=arr("b"),
                     k=[np.array([c.k[j] for c in cs]) for j in range(nb)],
                     tau=[np.array([c.tau[j] for c in cs]) for j in range(nb)])
        model = library_model(kind, p)
        r = vi.impact(model, np.array([c.m for c in cs]), np.array([c.v0 for c in cs]),
                      g=np.array([c.g for c in cs]), separation=separation)
        for j, i in enumerate(idx):
            d = {q: float(np.asarray(getattr(r, q))[j]) for q in QUANTITIES}
            d["rebound"] = bool(np.asarray(r.rebound)[j])
            out[i] = d
    return out


# ---------------------------------------------------------------------------
# comparison
# ---------------------------------------------------------------------------
def rel_err(a, b, floor=0.0):
    """|a - b| / max(|b|, floor); 0 when equal (also both inf), inf when only
    one is infinite or either is NaN."""
    if a == b:
        return 0.0
    if not (math.isfinite(a) and math.isfinite(b)):
        return math.inf
    return abs(a - b) / max(abs(b), floor, 1e-300)


def compare(case, lib, ref, floors=None):
    """Errors of the library against the reference for one case: a dict
    quantity -> relative error, plus ``rebound`` (0 or inf).

    Time floors: an event time near ``t = 0`` (the time of the largest force of
    Kelvin--Voigt just below eta = 1/2) is only determined to an absolute
    precision ~rtol/omega: times are compared relative to
    ``max(|t|, 1e-2 * fastest time scale)``.

    A rebound the reference cannot resolve (``rebound_unresolved``) is accepted
    when the library's restitution is below 1e-12 and its duration beyond the
    reference's tail time.

    A supremum the reference flags as ambiguous (equal to the limit to within
    its resolution, see reference.py) may be reported either at ``t = inf`` or at
    a finite time beyond the reference's tail time (a real overshoot smaller
    than 1e-9 of the limit); its value is compared as usual.
    """
    floors = dict(floors or {})
    tf = 1e-2 * case.fast_time
    errs = {"rebound": 0.0 if lib["rebound"] == ref["rebound"] else math.inf}
    unresolved = (ref.get("rebound_unresolved") and lib["rebound"]
                  and lib["restitution"] <= 1e-12 and lib["duration"] >= ref["tail_time"])
    if unresolved:
        # the reference saw no crossing before the transient relaxed to
        # round-off and cannot prove that none follows: a library rebound that
        # late and that slow is consistent with it
        errs["rebound"] = 0.0
    for q in QUANTITIES:
        if unresolved and q in ("duration", "restitution"):
            errs[q] = 0.0
            continue
        a, b = lib[q], ref[q]
        if math.isnan(a):
            errs[q] = math.inf
            continue
        fl = floors.get(q, tf if q in TIME_QUANTITIES else 0.0)
        e = rel_err(a, b, fl)
        if q == "time_of_max_displacement" and ref.get("t_m_ambiguous") or \
                q == "time_of_max_force" and ref.get("t_M_ambiguous"):
            if math.isinf(a) or a >= ref["tail_time"] * (1 - 1e-9):
                e = 0.0
        errs[q] = e
    return errs


_DIMLESS = ("eta", "zeta", "rho", "Lambda", "D")


def assert_agree(cases, libs, refs, tol, floors=None, what=""):
    """Assert every quantity of every reliable case agrees to ``tol``; report the
    worst offenders with their parameters."""
    bad = []
    worst = {q: 0.0 for q in QUANTITIES}
    for c, lib, ref in zip(cases, libs, refs):
        if not ref["reliable"]:
            continue
        errs = compare(c, lib, ref, floors)
        for q in QUANTITIES:
            worst[q] = max(worst[q], errs[q])
        for q, e in errs.items():
            if e > tol:
                bad.append((e, q, c, lib, ref))
    bad.sort(key=lambda z: -z[0] if math.isfinite(z[0]) else -1e300)
    lines = [f"{len(bad)} disagreement(s) {what} (tol {tol:g}); worst per quantity: "
             + ", ".join(f"{q}={v:.1e}" for q, v in worst.items())]
    for e, q, c, lib, ref in bad[:8]:
        lines.append(f"  {q}: rel err {e:.3g}; library {lib.get(q)!r} vs reference "
                     f"{ref.get(q)!r}; rebound lib={lib['rebound']} ref={ref['rebound']}; "
                     f"case kind={c.extra.get('kind')} kinf={c.kinf!r} b={c.b!r} k={c.k!r} "
                     f"tau={c.tau!r} m={c.m!r} v0={c.v0!r} g={c.g!r} "
                     f"{ {k: v for k, v in c.extra.items() if k in _DIMLESS} }")
    assert not bad, "\n".join(lines)
    return worst
