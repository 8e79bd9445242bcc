#!/usr/bin/env python3
r"""Throughput of the vectorised impact characteristics, side by side.

Run from the repository root::

    python3 benchmarks/bench_characteristics.py            # benchmark of record
    python3 benchmarks/bench_characteristics.py --quick    # smoke run (~10 s)
    python3 benchmarks/bench_characteristics.py --json out.json

This is a script, not a test.  In ONE run it measures, for Kelvin--Voigt and
Maxwell (closed forms, ``N = 10**6`` cases) and the standard solid (exact
exponential-sum solution + event search, ``N = 10**5`` cases):

* ``vi.impact(model, m, v0)`` on arrays of ``N`` random cases (all six
  characteristics), in cases/s;
* the *bare pass* over the same ``N``: ``np.exp(np.arctan(np.sqrt(a)))`` on a
  float64 array ``a`` of ``N`` elements (three ufunc passes, three freshly
  allocated temporaries, i.e. what one line of user numpy costs);
* the *six-output floor*: six ``np.multiply(a, 1.0)`` over the same ``a``, all
  six results kept alive -- the cost of merely producing six fresh float64
  arrays of ``N`` elements (allocation + first touch), which the library has to
  return; no implementation can be faster than this;
* a per-case ``scipy.integrate.solve_ivp`` loop (``rtol=1e-6``, RK45 and
  DOP853), the way a user would do it by hand: one Python call per case, with
  events ``F = 0`` (terminal, direction -1), ``xdot = 0`` (direction -1) and
  ``Fdot = 0`` (direction -1), computing all six quantities from the event
  times and states.  A random sample of ``--ivp-sample`` cases (default 200)
  is timed and the rate extrapolated to ``N``.

The machine is assumed to be shared and noisy: every measurement is repeated
in ``--rounds`` rounds, and within a round the vectorised call, its bare pass
and the solve_ivp loop are run back to back (interleaved), so that ratios are
formed from measurements taken close together.  The table reports the median
over rounds of each rate and the median over rounds of the per-round ratio.

Parameter ranges (independent draws, log-uniform unless said otherwise) are
printed with the results; they cover under- and over-damped regimes of every
model (see ``RANGES`` below).
"""

from __future__ import annotations

import argparse
import datetime as _dt
import gc
import json
import os
import platform
import subprocess
import sys
import time

import numpy as np
import scipy
from scipy.integrate import solve_ivp

from _bench_common import impact_events

import viscoimpact as vi

# ---------------------------------------------------------------------------
# parameter ranges
# ---------------------------------------------------------------------------
#: (low, high, distribution) of every random parameter.
RANGES = {
    "m [kg]": (1e-2, 1e1, "log-uniform"),
    "v0 [m/s]": (1e-1, 1e1, "log-uniform"),
    "k, k0 [N/m]": (1e3, 1e6, "log-uniform"),
    "KV eta = b/(2 sqrt(k m))": (0.02, 5.0, "log-uniform"),
    "Maxwell zeta = sqrt(k m)/(2 b)": (0.02, 5.0, "log-uniform"),
    "SLS rho = kinf/k0": (0.05, 0.95, "uniform"),
    "SLS Lambda = k0 tau^2/m": (1e-2, 1e2, "log-uniform"),
}


def _logu(rng, lo, hi, n):
    return np.exp(rng.uniform(np.log(lo), np.log(hi), n))


def draw(model, n, seed):
    """Random parameters of ``n`` cases: a dict of flat float arrays."""
    rng = np.random.default_rng(seed)
    m = _logu(rng, *RANGES["m [kg]"][:2], n)
    v0 = _logu(rng, *RANGES["v0 [m/s]"][:2], n)
    k = _logu(rng, *RANGES["k, k0 [N/m]"][:2], n)
    if model == "kelvin-voigt":
        eta = _logu(rng, *RANGES["KV eta = b/(2 sqrt(k m))"][:2], n)
        return dict(k=k, b=2.0 * eta * np.sqrt(k * m), m=m, v0=v0, loss=eta)
    if model == "maxwell":
        zeta = _logu(rng, *RANGES["Maxwell zeta = sqrt(k m)/(2 b)"][:2], n)
        return dict(k=k, b=np.sqrt(k * m) / (2.0 * zeta), m=m, v0=v0, loss=zeta)
    rho = rng.uniform(*RANGES["SLS rho = kinf/k0"][:2], n)
    lam = _logu(rng, *RANGES["SLS Lambda = k0 tau^2/m"][:2], n)
    return dict(k0=k, kinf=rho * k, tau=np.sqrt(lam * m / k), m=m, v0=v0, rho=rho, Lambda=lam)


def vectorised(model, p):
    """The call being benchmarked: all six characteristics of every case."""
    if model == "kelvin-voigt":
        mod = vi.KelvinVoigt(p["k"], p["b"])
    elif model == "maxwell":
        mod = vi.Maxwell(p["k"], p["b"])
    else:
        mod = vi.StandardSolid(p["k0"], p["kinf"], p["tau"])
    return vi.impact(mod, p["m"], p["v0"])


def bare_pass(a):
    """The reference: three numpy passes with fresh temporaries."""
    return np.exp(np.arctan(np.sqrt(a)))


def six_output_floor(a):
    """A lower bound for any implementation that returns six fresh arrays:
    six ``np.multiply(a, 1.0)`` results, all kept alive (no other work)."""
    return [np.multiply(a, 1.0) for _ in range(6)]


# ---------------------------------------------------------------------------
# solve_ivp by hand, one case at a time
# ---------------------------------------------------------------------------
def _ivp_case(rhs, force, dforce, y0, t_end, m, v0, scale, method, rtol):
    """Integrate one impact with events; return the six characteristics."""

    ev_F, ev_v, ev_dF = impact_events(force, dforce)

    sol = solve_ivp(rhs, (0.0, t_end), y0, method=method, rtol=rtol,
                    atol=1e-9 * scale, events=(ev_F, ev_v, ev_dF))
    tF, tv, tdF = sol.t_events
    yF, yv, ydF = sol.y_events
    if tF.size:
        tc, e = tF[0], -yF[0][1] / v0
    else:
        tc, e = np.inf, 0.0
    if tv.size:
        tm, xm = tv[0], yv[0][0]
    else:  # monotonic penetration: the supremum is at the end of the window
        tm, xm = np.inf, sol.y[0, -1]
    F0 = force(y0)
    FM, tM = F0, 0.0
    for t_, y_ in zip(tdF, ydF):
        f_ = force(y_)
        if f_ > FM:
            FM, tM = f_, t_
    return tc, e, xm, tm, FM, tM


def ivp_one(model, p, i, method, rtol):
    m, v0 = p["m"][i], p["v0"][i]
    if model == "kelvin-voigt":
        k, b = p["k"][i], p["b"][i]
        w0 = np.sqrt(k / m)

        def rhs(t, y):
            return [y[1], -(k * y[0] + b * y[1]) / m]

        def force(y):
            return k * y[0] + b * y[1]

        def dforce(y):
            return k * y[1] - b * (k * y[0] + b * y[1]) / m
        y0 = [0.0, v0]
        scale = np.array([v0 / w0, v0])
        t_end = 20.0 / w0
    elif model == "maxwell":
        k, b = p["k"][i], p["b"][i]
        w0 = np.sqrt(k / m)
        itau = k / b

        def rhs(t, y):
            return [y[1], -y[2] / m, k * y[1] - itau * y[2]]

        def force(y):
            return y[2]

        def dforce(y):
            return k * y[1] - itau * y[2]
        y0 = [0.0, v0, 0.0]
        scale = np.array([v0 / w0, v0, m * v0 * w0])
        t_end = 100.0 / w0
    else:
        k0, kinf, tau = p["k0"][i], p["kinf"][i], p["tau"][i]
        k1 = k0 - kinf
        w0 = np.sqrt(k0 / m)
        winf = np.sqrt(kinf / m)

        def rhs(t, y):
            return [y[1], -(kinf * y[0] + y[2]) / m, k1 * y[1] - y[2] / tau]

        def force(y):
            return kinf * y[0] + y[2]

        def dforce(y):
            return kinf * y[1] + k1 * y[1] - y[2] / tau
        y0 = [0.0, v0, 0.0]
        scale = np.array([v0 / w0, v0, m * v0 * w0])
        t_end = 50.0 / winf
    return _ivp_case(rhs, force, dforce, y0, t_end, m, v0, scale, method, rtol)


def ivp_loop(model, p, idx, method, rtol):
    return np.array([ivp_one(model, p, i, method, rtol) for i in idx])


# ---------------------------------------------------------------------------
# timing helpers
# ---------------------------------------------------------------------------
def timed(fn, *args):
    gc.collect()
    t0 = time.perf_counter()
    out = fn(*args)
    return time.perf_counter() - t0, out


def _git_state():
    here = os.path.dirname(os.path.abspath(__file__))
    try:
        rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=here,
                             capture_output=True, text=True, timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--",
                                "../src"], cwd=here,
                               capture_output=True, text=True, timeout=10).stdout.split()
        files = [f for f in dirty if f.endswith(".py")]
        return rev + (f" + uncommitted changes to {', '.join(files)}" if files else "")
    except Exception:  # pragma: no cover - informational only
        return "unknown"


def environment():
    env = {
        "date": _dt.datetime.now().astimezone().isoformat(timespec="seconds"),
        "python": sys.version.split()[0],
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "viscoimpact": getattr(vi, "__version__", "?"),
        "git": _git_state(),
        "viscoimpact_path": os.path.dirname(vi.__file__),
        "platform": platform.platform(),
        "cpu": _cpu_model(),
        "ncpu": os.cpu_count(),
        "OPENBLAS_CORETYPE": os.environ.get("OPENBLAS_CORETYPE", "(unset)"),
        "loadavg_start": _loadavg(),
    }
    try:
        from threadpoolctl import threadpool_info
        env["threadpoolctl"] = [
            {k: d.get(k) for k in ("internal_api", "version", "num_threads",
                                   "threading_layer", "architecture")}
            for d in threadpool_info()]
    except ImportError:
        env["threadpoolctl"] = "not installed"
    return env


def _cpu_model():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def _loadavg():
    try:
        return list(os.getloadavg())
    except OSError:
        return None


# ---------------------------------------------------------------------------
# main
# ---------------------------------------------------------------------------
MODELS = (("kelvin-voigt", "Kelvin-Voigt"), ("maxwell", "Maxwell"),
          ("standard-solid", "standard solid"))
NAMES = ("duration", "restitution", "max_displacement", "time_of_max_displacement",
         "max_force", "time_of_max_force")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true",
                    help="small N, few rounds (smoke run, not a measurement of record)")
    ap.add_argument("--rounds", type=int, default=None, help="interleaved rounds (default 5; quick 2)")
    ap.add_argument("--inner", type=int, default=None,
                    help="repeats of each fast (closed-form) measurement inside a round "
                         "(default 3; quick 2)")
    ap.add_argument("--ivp-sample", type=int, default=None,
                    help="cases timed with solve_ivp per model and method (default 200; quick 40)")
    ap.add_argument("--methods", default="RK45,DOP853", help="solve_ivp methods (comma separated)")
    ap.add_argument("--rtol", type=float, default=1e-6, help="solve_ivp rtol (default 1e-6)")
    ap.add_argument("--n-closed", type=int, default=None, help="N for KV and Maxwell (default 10**6)")
    ap.add_argument("--n-sls", type=int, default=None, help="N for the standard solid (default 10**5)")
    ap.add_argument("--seed", type=int, default=20130213)
    ap.add_argument("--json", metavar="FILE", help="also write all raw timings to FILE")
    args = ap.parse_args(argv)

    q = args.quick
    rounds = args.rounds or (2 if q else 5)
    inner = args.inner or (2 if q else 3)
    S = args.ivp_sample or (40 if q else 200)
    Nc = args.n_closed or (2 * 10**5 if q else 10**6)
    Ns = args.n_sls or (10**4 if q else 10**5)
    methods = [s.strip() for s in args.methods.split(",") if s.strip()]
    N = {"kelvin-voigt": Nc, "maxwell": Nc, "standard-solid": Ns}

    env = environment()
    print("viscoimpact characteristics benchmark")
    for key in ("date", "python", "numpy", "scipy", "viscoimpact", "viscoimpact_path", "git",
                "cpu", "ncpu",
                "OPENBLAS_CORETYPE", "threadpoolctl"):
        print(f"  {key:18s} {env[key]}")
    print(f"  rounds={rounds} inner={inner} ivp_sample={S} rtol={args.rtol} methods={methods}")
    print("  parameter ranges:")
    for key, (lo, hi, dist) in RANGES.items():
        print(f"    {key:32s} [{lo:g}, {hi:g}] {dist}")
    sys.stdout.flush()

    params = {mod: draw(mod, N[mod], args.seed + j) for j, (mod, _) in enumerate(MODELS)}
    bare_in = {n: np.random.default_rng(args.seed - 1).uniform(0.01, 10.0, n)
               for n in sorted(set(N.values()))}
    for mod, _ in MODELS:  # regime census
        p = params[mod]
        if mod == "standard-solid":
            print(f"  {mod}: N={N[mod]}")
        else:
            loss = p["loss"]
            print(f"  {mod}: N={N[mod]}, loss factor < 0.5: {np.mean(loss < 0.5):.0%}, "
                  f"< 1: {np.mean(loss < 1):.0%}, >= 1: {np.mean(loss >= 1):.0%}")
    # sample for solve_ivp: the first S cases (the draws are i.i.d.)
    idx = np.arange(S)

    # warm-up (imports, first-touch of every array, caches)
    for mod, _ in MODELS:
        small = {k: v[:256] for k, v in params[mod].items()}
        vectorised(mod, small)
        ivp_loop(mod, params[mod], idx[:2], methods[0], args.rtol)
    for a in bare_in.values():
        bare_pass(a)

    raw = {mod: {"vec": [], "bare": [], "floor6": [], **{f"ivp_{me}": [] for me in methods}}
           for mod, _ in MODELS}
    results = {}
    ivp_results = {}
    t_start = time.perf_counter()
    for r in range(rounds):
        for mod, _ in MODELS:
            n = N[mod]
            reps = inner if mod != "standard-solid" else 1
            for _ in range(reps):  # interleave: bare, floor, vectorised, bare, floor, ...
                tb, _out = timed(bare_pass, bare_in[n])
                raw[mod]["bare"].append((r, tb))
                del _out
                tf, _out = timed(six_output_floor, bare_in[n])
                raw[mod]["floor6"].append((r, tf))
                del _out
                tv, res = timed(vectorised, mod, params[mod])
                raw[mod]["vec"].append((r, tv))
                results[mod] = res
                del res
            for me in methods:
                ti, out = timed(ivp_loop, mod, params[mod], idx, me, args.rtol)
                raw[mod][f"ivp_{me}"].append((r, ti))
                ivp_results[(mod, me)] = out
        print(f"  round {r + 1}/{rounds} done ({time.perf_counter() - t_start:.0f} s)")
        sys.stdout.flush()
    env["loadavg_end"] = _loadavg()

    # ---- summarise -----------------------------------------------------------
    def per_round(samples, count):
        """Median rate [cases/s] of each round."""
        out = {}
        for r, t in samples:
            out.setdefault(r, []).append(count / t)
        return {r: float(np.median(v)) for r, v in out.items()}

    summary = {}
    for mod, label in MODELS:
        n = N[mod]
        vec = per_round(raw[mod]["vec"], n)
        bare = per_round(raw[mod]["bare"], n)
        floor6 = per_round(raw[mod]["floor6"], n)
        ivp = {me: per_round(raw[mod][f"ivp_{me}"], S) for me in methods}
        # reference solve_ivp: the fastest method in each round
        ivp_best = {r: max(ivp[me][r] for me in methods) for r in vec}
        s = {
            "N": n,
            "vectorised_rate": float(np.median(list(vec.values()))),
            "vectorised_time_s": float(n / np.median(list(vec.values()))),
            "bare_rate": float(np.median(list(bare.values()))),
            "floor6_rate": float(np.median(list(floor6.values()))),
            "floor6_vs_bare": float(np.median([floor6[r] / bare[r] for r in vec])),
            "ratio_vs_floor6": float(np.median([vec[r] / floor6[r] for r in vec])),
            "ivp_rate": {me: float(np.median(list(ivp[me].values()))) for me in methods},
            "ivp_best_rate": float(np.median(list(ivp_best.values()))),
            "ratio_vs_bare": float(np.median([vec[r] / bare[r] for r in vec])),
            "ratio_vs_ivp": float(np.median([vec[r] / ivp_best[r] for r in vec])),
            "ratio_vs_bare_rounds": [vec[r] / bare[r] for r in sorted(vec)],
            "ratio_vs_ivp_rounds": [vec[r] / ivp_best[r] for r in sorted(vec)],
        }
        # agreement of the hand-written solve_ivp loop with the library (sanity check)
        ref = np.stack([np.asarray(getattr(results[mod], k)).reshape(-1)[idx] for k in NAMES],
                       axis=1)
        agree = {}
        for me in methods:
            got = ivp_results[(mod, me)]
            dev = {}
            # compared where both say the impactor rebounds (finite duration)
            both = np.isfinite(ref[:, 0]) & np.isfinite(got[:, 0])
            for j, k in enumerate(NAMES):
                a, b = ref[:, j], got[:, j]
                fin = both & np.isfinite(a) & np.isfinite(b)
                if k in ("time_of_max_force",):
                    fin &= a > 0  # t_M = 0 (KV eta >= 1/2) has no relative scale
                den = np.abs(a[fin])
                dev[k] = float(np.max(np.abs(a[fin] - b[fin]) / den)) if fin.any() else None
            # rebound found by solve_ivp where the library proves there is none
            # (integration error in the decaying force tail), and the converse
            dev["spurious_rebound"] = int(np.sum(np.isinf(ref[:, 0]) & np.isfinite(got[:, 0])))
            dev["missed_rebound"] = int(np.sum(np.isfinite(ref[:, 0]) & np.isinf(got[:, 0])))
            dev["compared"] = int(both.sum())
            agree[me] = dev
        s["ivp_vs_library_max_rel_dev"] = agree
        summary[mod] = s

    print()
    print("Throughput [cases/s]; medians over rounds; ratios = median of per-round ratios")
    bare_def = "np.exp(np.arctan(np.sqrt(a))), float64, N elements, 3 new temporaries"
    hdr = (f"{'model':15s} {'N':>8s} {'vectorised':>11s} {'time':>8s} {'bare pass':>11s} "
           f"{'vec/bare':>8s} {'6-out floor':>11s} {'floor/bare':>10s} "
           + " ".join(f"{'ivp ' + me:>11s}" for me in methods) + f" {'vec/ivp':>9s}")
    print(hdr)
    print("-" * len(hdr))
    for mod, label in MODELS:
        s = summary[mod]
        print(f"{label:15s} {s['N']:8d} {s['vectorised_rate']:11.4g} "
              f"{s['vectorised_time_s']:7.3g}s {s['bare_rate']:11.4g} {s['ratio_vs_bare']:8.2g} "
              f"{s['floor6_rate']:11.4g} {s['floor6_vs_bare']:10.2f} "
              + " ".join(f"{s['ivp_rate'][me]:11.4g}" for me in methods)
              + f" {s['ratio_vs_ivp']:9.4g}")
    print()
    print(f"bare pass = {bare_def}")
    print("6-out floor = six np.multiply(a, 1.0) over the same a, all kept alive (producing six "
          "fresh result arrays, no arithmetic); floor/bare = the best vec/bare any "
          "implementation returning six new arrays can reach")
    print(f"ivp = per-case scipy.integrate.solve_ivp loop (rtol={args.rtol}, atol=1e-9 x state "
          f"scale, events F=0 terminal, xdot=0, Fdot=0), {S} cases timed and the rate "
          f"extrapolated to N; vec/ivp uses the faster method of each round")
    print("per-round ratios:")
    for mod, label in MODELS:
        s = summary[mod]
        print(f"  {label:15s} vec/bare " + " ".join(f"{x:.3f}" for x in s["ratio_vs_bare_rounds"])
              + "   vec/ivp " + " ".join(f"{x:.4g}" for x in s["ratio_vs_ivp_rounds"]))
    print()
    print("aims:")
    aims = {}
    for mod in ("kelvin-voigt", "maxwell"):
        ok = summary[mod]["ratio_vs_bare"] >= 0.3
        aims[f"{mod} >= 0.3 x bare"] = ok
        print(f"  {mod:15s} vectorised >= 0.3 x bare pass : "
              f"{summary[mod]['ratio_vs_bare']:.3f}  {'MET' if ok else 'NOT MET'}")
    ok = summary["standard-solid"]["ratio_vs_ivp"] >= 1000
    aims["standard-solid >= 1000 x solve_ivp"] = ok
    print(f"  {'standard-solid':15s} vectorised >= 1000 x solve_ivp: "
          f"{summary['standard-solid']['ratio_vs_ivp']:.4g}  {'MET' if ok else 'NOT MET'}")
    print()
    print("sanity: max relative deviation solve_ivp loop vs library over the sample "
          "(cases where both find a rebound)")
    for mod, label in MODELS:
        for me in methods:
            d = summary[mod]["ivp_vs_library_max_rel_dev"][me]
            print(f"  {label:15s} {me:7s} " + " ".join(
                f"{k.replace('time_of_', 't_').replace('max_', '')}="
                + (f"{d[k]:.1e}" if d[k] is not None else "-") for k in NAMES)
                + f" | compared {d['compared']}, spurious rebound {d['spurious_rebound']},"
                f" missed {d['missed_rebound']}")
    print(f"  loadavg start {env['loadavg_start']} end {env['loadavg_end']}")

    if args.json:
        doc = {"environment": env, "settings": {
            "quick": q, "rounds": rounds, "inner": inner, "ivp_sample": S, "rtol": args.rtol,
            "methods": methods, "N": N, "seed": args.seed,
            "ranges": {k: list(v) for k, v in RANGES.items()}, "bare_pass": bare_def,
            "six_output_floor": "six np.multiply(a, 1.0), all kept alive"},
            "summary": summary, "aims": aims,
            "raw_seconds": {mod: {k: v for k, v in d.items()} for mod, d in raw.items()}}
        with open(args.json, "w") as f:
            json.dump(doc, f, indent=1, default=str)
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
