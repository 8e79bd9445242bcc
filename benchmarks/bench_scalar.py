#!/usr/bin/env python3
r"""The cost of one scalar call of ``vi.impact``, side by side with what a user
would write instead (issue 17).

Run from the repository root::

    python3 benchmarks/bench_scalar.py              # ~1 min
    python3 benchmarks/bench_scalar.py --rounds 15 --json benchmarks/results/scalar.json
    VISCOIMPACT_NO_NUMBA=1 python3 benchmarks/bench_scalar.py --rounds 15 \
        --json benchmarks/results/scalar_numpy.json          # without the accelerator

This is a script, not a test.  In ONE run, in interleaved rounds (every
variant once per round, ratios formed within the round, medians over the
rounds, CPU time of the process), it measures:

A. Kelvin--Voigt (k = 1e6 N/m, b = 100 N s/m, m = 0.1 kg, v0 = 1 m/s, no
   gravity): the six characteristics by the closed forms (1.10)--(1.22) of
   the paper written out in plain Python with :mod:`math` (the reference,
   0.8 us on an idle core), against ``vi.impact(model, m, v0)`` on a model
   built once, ``vi.impact(vi.KelvinVoigt(k, b), m, v0)`` (the model built in
   the call, as in a user's optimiser) and with ``numpy.float64`` inputs; the
   same for Maxwell (zeta = 0.4).  Acceptance: ``vi.impact`` <= 20x the
   plain-Python formula.
B. a standard solid with gravity (k0 = 1e6, kinf = 5e5 N/m, tau = 1e-4 s,
   m = 0.1 kg, v0 = 1 m/s, g = 9.81 m/s^2): ``vi.impact`` against ONE
   hand-written ``scipy.integrate.solve_ivp`` call of the same equations of
   motion (state x, v and the branch force; RK45, rtol 1e-6, the three
   events a user needs for the six characteristics: F = 0 terminal, v = 0,
   dF/dt = 0).  Acceptance: ``vi.impact`` <= 0.2x one solve_ivp call.  Split
   into the solver itself (with the accelerator the fused compiled kernel on
   the one case, ``impact._lean_compiled``; without it ``impact._general``, the
   numpy exact solution and its event search) and the overhead around it
   (validation, dispatch, the result).

Every value of the library is compared to the plain-Python formula (A) and
to the solve_ivp call (B) and the largest relative difference is printed,
so the variants are known to compute the same thing.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import math
import os
import platform
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp

from _bench_common import git_commit

import viscoimpact as vi

imp = sys.modules["viscoimpact.impact"]
CHAR = tuple(vi.CHARACTERISTICS)

K, B, M, V0 = 1e6, 100.0, 0.1, 1.0                     # Kelvin-Voigt: eta = 0.158
KM, BM = 1e6, math.sqrt(1e6 * 0.1) / (2 * 0.4)        # Maxwell: zeta = 0.4
K0, KINF, TAU, G = 1e6, 5e5, 1e-4, 9.81               # standard solid under gravity


# ---------------------------------------------------------------------------
# what a user writes instead
# ---------------------------------------------------------------------------
def kv_formula(k, b, m, v0):
    """The six Kelvin-Voigt characteristics, Eqs. (1.10)-(1.22), eta < 1/2."""
    w0 = math.sqrt(k / m)
    eta = b / (2.0 * math.sqrt(k * m))
    s = math.sqrt(1.0 - eta * eta)
    th = math.atan2(s, eta)
    A = th / s
    tM = max(3.0 * th - math.pi, 0.0) / s
    return (2.0 * A / w0, math.exp(-2.0 * eta * A), v0 / w0 * math.exp(-eta * A), A / w0,
            m * v0 * w0 * max(math.exp(-eta * tM), 2.0 * eta), tM / w0)


def maxwell_formula(k, b, m, v0):
    """The six Maxwell characteristics, Eqs. (2.8)-(2.13), zeta < 1."""
    w0 = math.sqrt(k / m)
    z = math.sqrt(k * m) / (2.0 * b)
    s = math.sqrt(1.0 - z * z)
    th = math.atan2(s, z)
    return (math.pi / (s * w0), math.exp(-math.pi * z / s),
            v0 / w0 * (2.0 * z + math.exp(-z * (math.pi - th) / s)), (math.pi - th) / (s * w0),
            m * v0 * w0 * math.exp(-z * th / s), th / s / w0)


def sls_solve_ivp(k0, kinf, tau, m, v0, g):
    """One solve_ivp call for the standard solid under gravity: state (x, v,
    F1), F = kinf x + F1, F1' = (k0 - kinf) v - F1/tau, m v' = m g - F."""
    k1 = k0 - kinf

    def rhs(t, y):
        x, v, f1 = y
        return (v, g - (kinf * x + f1) / m, k1 * v - f1 / tau)

    def force(t, y):
        return kinf * y[0] + y[2]
    force.terminal, force.direction = True, -1

    def vel(t, y):
        return y[1]
    vel.direction = -1

    def dforce(t, y):
        return kinf * y[1] + k1 * y[1] - y[2] / tau
    dforce.direction = -1
    T = 20.0 * math.pi * math.sqrt(m / k0)
    sol = solve_ivp(rhs, (0.0, T), (0.0, v0, 0.0), rtol=1e-6,
                    atol=(1e-12 * v0 * T, 1e-12 * v0, 1e-12 * k0 * v0 * T),
                    events=(force, vel, dforce))
    tc = sol.t_events[0][0]
    vc = sol.y_events[0][0][1]
    tm, xm = sol.t_events[1][0], sol.y_events[1][0][0]
    tM = sol.t_events[2][0]
    FM = kinf * sol.y_events[2][0][0] + sol.y_events[2][0][2]
    return (tc, -vc / v0, xm, tm, FM, tM)


# ---------------------------------------------------------------------------
def per_call(fn, n):
    """CPU time of one call [s], over ``n`` calls."""
    t = time.process_time()
    for _ in range(n):
        fn()
    return (time.process_time() - t) / n


def rel_diff(lib, ref):
    return max(abs(float(getattr(lib, q)) - r) / abs(r) for q, r in zip(CHAR, ref) if r)


def env_info():
    import scipy
    commit = git_commit()
    from viscoimpact import _accel      # issue 17's accelerator
    accel = (f"numba {_accel.numba_version()}" if _accel.enabled() else
             "numpy path (numba not installed, or VISCOIMPACT_NO_NUMBA=1)")
    return dict(date=_dt.datetime.now().isoformat(timespec="seconds"),
                command=" ".join([os.path.basename(sys.executable)] + sys.argv),
                python=platform.python_version(), numpy=np.__version__,
                scipy=scipy.__version__, viscoimpact=vi.__version__, commit=commit,
                accelerator=accel, cpus=os.cpu_count(), load_start=os.getloadavg())


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rounds", type=int, default=15)
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    info = env_info()

    kv = vi.KelvinVoigt(K, B)
    mx = vi.Maxwell(KM, BM)
    sls = vi.StandardSolid(K0, KINF, TAU)
    f64 = np.float64
    # the solver of B alone: the case prepared as impact() prepares it
    cases = (np.array([KINF]), np.array([0.0]), np.array([[K0 - KINF]]), np.array([[TAU]]),
             np.array([M]), np.array([V0]), np.array([G]))
    Ma, Va, Ga = np.array(M), np.array(V0), np.array(G)
    lean_args = (KINF, 0.0, (K0 - KINF,), (TAU,), M, V0, G, "force")
    if imp._lean_compiled(*lean_args) is not None:      # the compiled kernel on one case
        def solver_alone():
            return imp._lean_compiled(*lean_args)
    else:                                               # the numpy path's solver
        def solver_alone():
            return imp._general(sls, Ma, Va, Ga, "force", (), cases=cases)

    A = {  # label: (function, calls per round)
        "plain-Python formula (math), Kelvin-Voigt": (lambda: kv_formula(K, B, M, V0), 20000),
        "vi.impact(model, m, v0), Kelvin-Voigt": (lambda: vi.impact(kv, M, V0), 2000),
        "vi.impact(vi.KelvinVoigt(k, b), m, v0)": (
            lambda: vi.impact(vi.KelvinVoigt(K, B), M, V0), 2000),
        "vi.impact(model, float64 m, float64 v0), Kelvin-Voigt": (
            lambda: vi.impact(kv, f64(M), f64(V0)), 2000),
        "plain-Python formula (math), Maxwell": (lambda: maxwell_formula(KM, BM, M, V0), 20000),
        "vi.impact(model, m, v0), Maxwell": (lambda: vi.impact(mx, M, V0), 2000),
    }
    Bv = {
        "one hand-written solve_ivp call (RK45, rtol 1e-6, 3 events)": (
            lambda: sls_solve_ivp(K0, KINF, TAU, M, V0, G), 20),
        "vi.impact(model, m, v0, g=g), standard solid": (lambda: vi.impact(sls, M, V0, g=G), 20),
        "  its solver alone (the kernel call of the scalar route, or impact._general)": (
            solver_alone, 20),
    }
    # the values agree (so the variants compute the same thing)
    checks = {
        "Kelvin-Voigt: vi.impact vs the formula (max rel. diff.)":
            rel_diff(vi.impact(kv, M, V0), kv_formula(K, B, M, V0)),
        "Maxwell: vi.impact vs the formula (max rel. diff.)":
            rel_diff(vi.impact(mx, M, V0), maxwell_formula(KM, BM, M, V0)),
        "standard solid + gravity: vi.impact vs solve_ivp rtol 1e-6 (max rel. diff.)":
            rel_diff(vi.impact(sls, M, V0, g=G), sls_solve_ivp(K0, KINF, TAU, M, V0, G)),
    }
    for fn, n in list(A.values()) + list(Bv.values()):       # warm up (imports, caches)
        per_call(fn, max(1, n // 20))
    times = {k: [] for k in list(A) + list(Bv)}
    for r in range(args.rounds):
        for group in (A, Bv):
            for label, (fn, n) in group.items():
                times[label].append(per_call(fn, n))
    ref_kv = np.array(times["plain-Python formula (math), Kelvin-Voigt"])
    ref_mx = np.array(times["plain-Python formula (math), Maxwell"])
    ref_ivp = np.array(times["one hand-written solve_ivp call (RK45, rtol 1e-6, 3 events)"])
    rows = []
    for label, t in times.items():
        t = np.array(t)
        ref, refname = ((ref_mx, "Maxwell formula") if "Maxwell" in label else
                        (ref_ivp, "solve_ivp call") if label in Bv else (ref_kv, "KV formula"))
        rows.append(dict(variant=label, us=float(np.median(t)) * 1e6,
                         ratio=float(np.median(t / ref)), ratio_to=refname))
    lib = np.array(times["vi.impact(model, m, v0, g=g), standard solid"])
    core = np.array(times["  its solver alone (the kernel call of the scalar route, or impact._general)"])
    overhead = dict(us=float(np.median(lib - core)) * 1e6,
                    ratio_to_solve_ivp=float(np.median((lib - core) / ref_ivp)),
                    fraction_of_call=float(np.median((lib - core) / lib)))
    info["load_end"] = os.getloadavg()

    lines = [f"date {info['date']}  commit {info['commit']}  command `{info['command']}`",
             f"python {info['python']}, numpy {info['numpy']}, scipy {info['scipy']}; "
             f"accelerator: {info['accelerator']}; {info['cpus']} CPUs, load average "
             f"{info['load_start'][0]:.1f} at start, {info['load_end'][0]:.1f} at end; "
             f"median of {args.rounds} interleaved rounds, CPU time", "",
             "| variant | per call | ratio | to |", "|---|---:|---:|---|"]
    for r in rows:
        lines.append(f"| {r['variant'].strip()} | {r['us']:.1f} us | {r['ratio']:.2f} "
                     f"| {r['ratio_to']} |")
    lines += ["", f"- standard solid + gravity, overhead around the solver: "
                  f"{overhead['us']:.0f} us = {overhead['ratio_to_solve_ivp']:.3f}x one "
                  f"solve_ivp call ({100 * overhead['fraction_of_call']:.1f} % of the call)"]
    lines += [f"- {k}: {v:.1e}" for k, v in checks.items()]
    text = "\n".join(lines)
    print(text)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(dict(info=info, rows=rows, overhead=overhead, checks=checks,
                           times_s=times), f, indent=1)


if __name__ == "__main__":
    main()
