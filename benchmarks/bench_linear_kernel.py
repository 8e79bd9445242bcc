#!/usr/bin/env python3
r"""The general linear path with and without the compiled kernels (issue 17).

Run from the repository root (numba installed: ``pip install -e .[fast]``)::

    python3 benchmarks/bench_linear_kernel.py                 # N = 10**5, 3 rounds
    python3 benchmarks/bench_linear_kernel.py --quick         # smoke run
    python3 benchmarks/bench_linear_kernel.py --json benchmarks/results/linear_kernel.json
    python3 benchmarks/bench_linear_kernel.py --works extra   # Prony-3 and Maxwell, gravity

A script, not a test.  In ONE run, for each workload -- standard solid,
Prony series of 3 branches, Kelvin--Voigt with gravity, standard solid with
gravity -- and in ``--rounds`` interleaved rounds it measures, in cases/s:

* ``kernel``: ``vi.impact(model, m, v0, g=g)`` on ``N`` random cases with
  numba active (the compiled exact solution and event search);
* ``numpy``: the same call with ``VISCOIMPACT_NO_NUMBA=1`` (the numpy path,
  the reference), timed on the first ``--n-numpy`` cases and counted per case
  (its cost is linear in N: it is vectorised in blocks of 32768);
* ``direct``: the fused kernel ``characteristics_kernel`` called on flat
  arrays (no validation, no units; since fd6de15 any Prony series);
* ``ivp``: a per-case ``scipy.integrate.solve_ivp`` loop (RK45 and DOP853,
  ``rtol=1e-6``, ``atol=1e-9`` x state scale, events F = 0 terminal, v = 0,
  F' = 0), all six characteristics from the event states, the way a user
  would write it; ``--ivp-sample`` random cases timed and the rate counted
  per case.  The faster method of each round is used.

Ratios are formed within each round and the median over rounds is reported
(the machine is shared: see ``loadavg`` in the output).  Before the rounds,
every workload is solved once by both paths and the largest relative
difference of each characteristic (kernel vs numpy) printed, and the ivp
sample is compared with the library.  The first call of each kernel
(compilation, or loading numba's on-disk cache) is excluded and reported.
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp

from _bench_common import cpu_model, git_commit, impact_events

import viscoimpact as vi
from viscoimpact import _accel
from viscoimpact.impact import CHARACTERISTICS

G = 9.80665


def _logu(rng, lo, hi, n):
    return np.exp(rng.uniform(np.log(lo), np.log(hi), n))


def draw(work, n, seed):
    """Random cases of a workload: dict with kinf, b, k (n, nb), tau (n, nb), m, v0, g."""
    rng = np.random.default_rng(seed)
    m = _logu(rng, 1e-2, 1e1, n)
    v0 = _logu(rng, 1e-1, 1e1, n)
    k0 = _logu(rng, 1e3, 1e6, n)
    g = G if work.endswith("+g") else 0.0
    if work.startswith("kv"):
        eta = _logu(rng, 0.02, 5.0, n)
        return dict(kinf=k0, b=2 * eta * np.sqrt(k0 * m), k=np.zeros((n, 0)), tau=np.zeros((n, 0)),
                    m=m, v0=v0, g=g)
    if work.startswith("mx"):
        # Maxwell (kinf = 0, one branch): zeta = 1/(2 w0 tau) over 0.05..5
        zeta = _logu(rng, 0.05, 5.0, n)
        tau = 1.0 / (2.0 * zeta * np.sqrt(k0 / m))
        return dict(kinf=np.zeros(n), b=np.zeros(n), k=k0[:, None], tau=tau[:, None],
                    m=m, v0=v0, g=g)
    if work.startswith("sls"):
        rho = rng.uniform(0.05, 0.95, n)
        lam = _logu(rng, 1e-2, 1e2, n)
        tau = np.sqrt(lam * m / k0)
        return dict(kinf=rho * k0, b=np.zeros(n), k=((1 - rho) * k0)[:, None], tau=tau[:, None],
                    m=m, v0=v0, g=g)
    # Prony, 3 branches: rates spread over the contact time scale
    rho = rng.uniform(0.05, 0.95, n)
    w = rng.dirichlet(np.ones(3), n)
    T = np.sqrt(m / k0)
    tau = T[:, None] * _logu(rng, 1e-1, 1e1, 3 * n).reshape(n, 3)
    return dict(kinf=rho * k0, b=np.zeros(n), k=((1 - rho) * k0)[:, None] * w, tau=tau,
                m=m, v0=v0, g=g)


def model_of(p):
    return vi.Prony(p["kinf"], list(p["k"].T), list(p["tau"].T), b=p["b"])


def library(p, numpy_path):
    os.environ["VISCOIMPACT_NO_NUMBA"] = "1" if numpy_path else "0"
    try:
        return vi.impact(model_of(p), p["m"], p["v0"], g=p["g"])
    finally:
        os.environ["VISCOIMPACT_NO_NUMBA"] = "0"


def direct(p):
    from viscoimpact.solvers._kernel_linear import characteristics_kernel
    n = p["m"].size
    res = np.empty((n, 6))
    st = np.zeros(n, dtype=np.int64)
    g = np.full(n, float(p["g"]))
    characteristics_kernel(True, p["kinf"], p["b"], np.ascontiguousarray(p["k"]),
                           np.ascontiguousarray(p["tau"]), p["m"], p["v0"], g, res, st)
    return res, st


def take(p, idx):
    return {key: (v[idx] if isinstance(v, np.ndarray) else v) for key, v in p.items()}


# ---------------------------------------------------------------------------
# solve_ivp by hand, one case at a time (any Prony model, gravity)
# ---------------------------------------------------------------------------
def ivp_one(p, i, method, rtol):
    kinf, b, m, v0, g = p["kinf"][i], p["b"][i], p["m"][i], p["v0"][i], float(p["g"])
    k, tau = p["k"][i], p["tau"][i]
    nb = k.size
    k0 = kinf + k.sum()
    w0 = np.sqrt(k0 / m)
    itau = 1.0 / tau if nb else tau

    def rhs(t, y):
        Fb = y[2:]
        F = kinf * y[0] + b * y[1] + Fb.sum()
        return np.concatenate(([y[1], g - F / m], k * y[1] - itau * Fb))

    def force(y):
        return kinf * y[0] + b * y[1] + y[2:].sum()

    def dforce(y):
        F = force(y)
        acc = g - F / m
        return kinf * y[1] + b * acc + (k * y[1] - itau * y[2:]).sum()

    ev_F, ev_v, ev_dF = impact_events(force, dforce)

    y0 = np.concatenate(([0.0, v0], np.zeros(nb)))
    xs = max(v0 / w0, g / w0 ** 2)
    scale = np.concatenate(([xs, max(v0, g / w0)], np.full(nb, m * xs * w0 ** 2)))
    winf = np.sqrt(max(kinf, 1e-3 * k0) / m)
    sol = solve_ivp(rhs, (0.0, 50.0 / winf), y0, method=method, rtol=rtol, atol=1e-9 * scale,
                    events=(ev_F, ev_v, ev_dF))
    tF, tv, tdF = sol.t_events
    yF, yv, ydF = sol.y_events
    tc, e = (tF[0], -yF[0][1] / v0) if tF.size else (np.inf, 0.0)
    tm, xm = (tv[0], yv[0][0]) if tv.size else (np.inf, sol.y[0, -1])
    FM, tM = force(y0), 0.0
    for t_, y_ in zip(tdF, ydF):
        if force(y_) > FM:
            FM, tM = force(y_), t_
    return tc, e, xm, tm, FM, tM


def ivp_loop(p, idx, method, rtol):
    return np.array([ivp_one(p, i, method, rtol) for i in idx])


def timed(fn, *a):
    gc.collect()
    t0 = time.perf_counter()
    out = fn(*a)
    return time.perf_counter() - t0, out


WORKS = (("sls", "standard solid"), ("prony3", "Prony, 3 branches"),
         ("kv+g", "Kelvin-Voigt, gravity"), ("sls+g", "standard solid, gravity"))
#: more models with gravity (``--works all``); drawn with the seeds that follow
#: the four above, so that those four draws stay the same
EXTRA = (("prony3+g", "Prony, 3 branches, gravity"), ("mx+g", "Maxwell, gravity"))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--n", type=int, default=None, help="cases (default 10**5; quick 10**4)")
    ap.add_argument("--n-numpy", type=int, default=None,
                    help="cases timed on the numpy path (default 10**4; quick 2000)")
    ap.add_argument("--rounds", type=int, default=None, help="default 3; quick 1")
    ap.add_argument("--ivp-sample", type=int, default=None, help="default 60; quick 15")
    ap.add_argument("--rtol", type=float, default=1e-6)
    ap.add_argument("--seed", type=int, default=17)
    ap.add_argument("--json", metavar="FILE")
    ap.add_argument("--works", choices=("record", "all", "extra"), default="record",
                    help="record: the four workloads of record (default); extra: Prony-3 and "
                         "Maxwell with gravity; all: the six")
    args = ap.parse_args(argv)
    q = args.quick
    N = args.n or (10**4 if q else 10**5)
    Nn = min(N, args.n_numpy or (2000 if q else 10**4))
    rounds = args.rounds or (1 if q else 3)
    S = args.ivp_sample or (15 if q else 60)
    if not _accel.enabled():
        sys.exit("bench_linear_kernel: numba is not installed (pip install -e .[fast]) or "
                 "VISCOIMPACT_NO_NUMBA is set")
    rev = git_commit()
    import numba
    import scipy
    env = dict(python=sys.version.split()[0], numpy=np.__version__, scipy=scipy.__version__,
               numba=numba.__version__, git=rev, ncpu=os.cpu_count(), cpu=cpu_model(),
               loadavg=os.getloadavg())
    print("viscoimpact general linear path: compiled kernel vs numpy vs solve_ivp")
    for key, v in env.items():
        print(f"  {key:8s} {v}")
    print(f"  N={N} (numpy path timed on {Nn}), rounds={rounds}, ivp sample={S}, rtol={args.rtol}")
    seeds = {w: args.seed + j for j, (w, _) in enumerate(WORKS + EXTRA)}
    works = {"record": WORKS, "extra": EXTRA, "all": WORKS + EXTRA}[args.works]
    data = {w: draw(w, N, seeds[w]) for w, _ in works}
    out = dict(env=env, N=N, N_numpy=Nn, rounds=rounds, ivp_sample=S, rtol=args.rtol, works={})
    # first calls: compile or load the cache; agreement kernel vs numpy
    w0 = works[0][0]
    t_first, _ = timed(library, take(data[w0], np.arange(10)), False)
    t_first_d, _ = timed(direct, take(data[w0], np.arange(10)))
    print(f"  first call (compile or cache load): impact {t_first:.2f} s, direct kernel "
          f"{t_first_d:.2f} s")
    out["first_call_s"] = dict(impact=t_first, direct=t_first_d)
    rng = np.random.default_rng(args.seed)
    for w, label in works:
        p = take(data[w], np.arange(Nn))
        a, b = library(p, True), library(p, False)
        dev = {}
        for c in CHARACTERISTICS:
            x, y = np.asarray(getattr(a, c)), np.asarray(getattr(b, c))
            fin = np.isfinite(x)
            same_inf = bool(np.array_equal(fin, np.isfinite(y)))
            d = np.abs(x[fin] - y[fin]) / np.maximum(np.abs(x[fin]), 1e-300)
            dev[c] = float(d.max()) if d.size and same_inf else (0.0 if same_inf else np.inf)
        sample = rng.choice(Nn, size=S, replace=False)
        ivp = ivp_loop(p, sample, "DOP853", args.rtol)
        lib = np.stack([np.asarray(getattr(b, c))[sample] for c in CHARACTERISTICS], axis=1)
        both = np.isfinite(ivp[:, 0]) & np.isfinite(lib[:, 0])
        with np.errstate(invalid="ignore", divide="ignore"):
            rel = np.abs(ivp[both] - lib[both]) / np.abs(lib[both])
        ivp_dev = np.nanmax(np.where(np.isfinite(rel), rel, np.nan), axis=0) if both.any() \
            else np.zeros(6)
        print(f"  {label}: kernel vs numpy max rel. dev. " +
              " ".join(f"{c[:14]}={v:.1e}" for c, v in dev.items()))
        print(f"  {'':{len(label)}}  solve_ivp (DOP853) vs library over the sample " +
              " ".join(f"{v:.1e}" for v in ivp_dev) +
              f" ({int(both.sum())} rebounds, {int((np.isfinite(ivp[:, 0]) != np.isfinite(lib[:, 0])).sum())} disagree)")
        out["works"][w] = dict(label=label, kernel_vs_numpy=dev, ivp_vs_library=ivp_dev.tolist(),
                               rounds=[])
    sys.stdout.flush()
    covered = {w for w, _ in WORKS + EXTRA}      # the fused kernel: any Prony series
    for r in range(rounds):
        for w, label in works:
            p = data[w]
            rec = {}
            t, _ = timed(library, p, False)
            rec["kernel"] = N / t
            t, _ = timed(library, take(p, np.arange(Nn)), True)
            rec["numpy"] = Nn / t
            if w in covered:
                t, (_, st) = timed(direct, p)
                rec["direct"] = N / t
                rec["direct_handed_back"] = int(np.count_nonzero(st))
            sample = rng.choice(N, size=S, replace=False)
            for me in ("RK45", "DOP853"):
                t, _ = timed(ivp_loop, p, sample, me, args.rtol)
                rec[f"ivp_{me}"] = S / t
            rec["ivp"] = max(rec["ivp_RK45"], rec["ivp_DOP853"])
            rec["loadavg"] = os.getloadavg()[0]
            out["works"][w]["rounds"].append(rec)
        print(f"  round {r + 1}/{rounds} done (load {os.getloadavg()[0]:.1f})")
        sys.stdout.flush()
    print()
    print(f"{'workload':26s} {'kernel/s':>10s} {'numpy/s':>10s} {'direct/s':>10s} {'ivp/s':>8s}"
          f" {'kernel/numpy':>12s} {'kernel/ivp':>10s} {'direct/ivp':>10s}")
    for w, label in works:
        R = out["works"][w]["rounds"]

        def med(f):
            v = [f(x) for x in R]
            return float(np.median(v)) if v else float("nan")
        s = dict(kernel=med(lambda x: x["kernel"]), numpy=med(lambda x: x["numpy"]),
                 direct=med(lambda x: x.get("direct", np.nan)), ivp=med(lambda x: x["ivp"]),
                 kernel_vs_numpy=med(lambda x: x["kernel"] / x["numpy"]),
                 kernel_vs_ivp=med(lambda x: x["kernel"] / x["ivp"]),
                 direct_vs_ivp=med(lambda x: x.get("direct", np.nan) / x["ivp"]))
        out["works"][w]["summary"] = s
        print(f"{label:26s} {s['kernel']:10.3g} {s['numpy']:10.3g} {s['direct']:10.3g} "
              f"{s['ivp']:8.3g} {s['kernel_vs_numpy']:12.1f} {s['kernel_vs_ivp']:10.0f} "
              f"{s['direct_vs_ivp']:10.0f}")
    print("(medians over rounds of per-round rates and ratios; ivp = the faster of RK45 and "
          "DOP853 in each round)")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=1, default=float)
        print(f"wrote {args.json}")
    return out


if __name__ == "__main__":
    main()
