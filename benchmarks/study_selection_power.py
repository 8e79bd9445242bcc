"""How well can one trace tell a standard solid from a Maxwell fluid?  The power
of the best possible test, from the noise-free trace.

The recovery study (``study_identification.py``) finds ``select`` naming Maxwell
on 32 % of its standard-solid traces with ringing (truth k0 = 3e6 N/m, rho = 0.1,
tau = 3.5e-4 s, 100 g from 50 mm, 50 kHz).  This script measures how much the
data can say at all.  For a nested pair (Maxwell is the standard solid at
rho -> 0) under Gaussian noise of known covariance Sigma, the likelihood-ratio
statistic of the true model against the nested one is non-central chi-square
with one degree of freedom and non-centrality

    lambda = min over the nested model's parameters of  d^T Sigma^-1 d,

``d`` the difference between the true noise-free force and the nested model's.
No test that keeps its false alarms on Maxwell traces at alpha can name the
standard solid more often than ``P(chi2_1(lambda) > c_alpha)`` (c_alpha the
boundary-corrected critical value: rho = 0 is at the edge of its range, the null
distribution is the 50:50 mixture of chi2_0 and chi2_1).  That is the power of an
oracle that knows the noise exactly; ``select`` estimates the noise and the
ringing's four parameters from the same 36 samples, and can only do worse.

Sigma here is the study's noise: AR(1), lag-1 0.7, marginal sd 0.5 % of the peak
force.  Three rows per rho: Maxwell alone; Maxwell with the study's nuisance term
(a damped mode from the contact start, ``identify.ringing``), fitted as the study's
fits do, which can take up part of ``d``; and (``--draws N``) the data with the
study's ringing in them, N draws, each fitted by both families with the mode
(lambda the difference of their whitened chi-squares: the fitted mode does not fit
the data's ringing exactly).  The minima are found by the library's least squares
on the AR(1)-whitened residuals, started from the ordinary fit (the standard solid
also from the truth).  ``--repeats k``: k drops fitted jointly have k times the
lambda of one (the same noise-free trace, independent noise); with the draws each
drop has its own ringing, lambda the sum of k draws'.

    python benchmarks/study_selection_power.py --rho 0.05 0.1 0.2 0.3
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math

import numpy as np
from scipy import stats

from viscoimpact.constants import STANDARD_GRAVITY
from viscoimpact.identify import TraceData, fit
from viscoimpact.identify.engine import _Engine
from viscoimpact.identify.recovery import TRUTHS, ringing_signal, truth_model
from viscoimpact.lab.synthesis import synthesize_trace

PHI = 0.7          # the study's AR(1) noise (identify.recovery)
SD = 5e-3          # its marginal sd over the peak force


def noise_free_data(rho, m=0.1, h0=0.05, rate=50e3, ring_seed=None):
    """The study's standard-solid trace without noise, as the fit sees it; with
    ``ring_seed`` the study's ringing drawn with that seed is added."""
    mdl, _ = truth_model("standard-solid", {**TRUTHS["standard-solid"], "rho": rho})
    pre = 2e-3
    t_imp = pre + 0.37 / rate
    t, F = synthesize_trace(mdl, m, h0=h0, g=STANDARD_GRAVITY, rate=rate, t_impact=t_imp,
                            pre=pre)
    peak = float(F.max())
    if ring_seed is not None:
        F = F + ringing_signal(t, t_imp, peak, np.random.default_rng(ring_seed))
    inside = np.nonzero(F > 0)[0]
    pad = max(3, int(0.1 * inside.size))
    win = slice(inside[0] - pad, inside[-1] + pad + 1)
    v0 = math.sqrt(2 * STANDARD_GRAVITY * h0)
    return TraceData(t[win] - t_imp, F[win], m, v0, STANDARD_GRAVITY, sigma=SD * peak), peak


def whitened(r):
    """AR(1)-whitened residuals, in units of the innovation sd (r in units of the
    marginal sd): their sum of squares is r^T Sigma^-1 r."""
    e = np.empty_like(r)
    e[..., 0] = r[..., 0]
    e[..., 1:] = (r[..., 1:] - PHI * r[..., :-1]) / math.sqrt(1 - PHI * PHI)
    return e


def noncentrality(data, nested, ringing, params=None):
    """min over the family ``nested`` (+ ringing) of d^T Sigma^-1 d (its fit
    from ``params``, default its guess)."""
    res = fit(nested, data, ringing=ringing, params=params)
    prob = res._problem
    specs = [dataclasses.replace(s, start=res.params[s.name]) if s.vary else s
             for s in res._eng.specs]

    def evaluate(rows):
        return whitened(np.asarray(prob.evaluate(rows), float))

    eng = _Engine(specs, evaluate)
    u, r, *_ = eng.run(None)
    lam = float(np.dot(r, r))
    lam_ols = float(np.sum(whitened(np.asarray(res.residual, float)) ** 2))
    return min(lam, lam_ols), res


def power(lam, alpha=0.05, repeats=1):
    """P(chi2_1(k lambda) > c), c the boundary-corrected critical value."""
    c = stats.chi2.isf(2 * alpha, 1)
    return float(stats.ncx2.sf(c, 1, repeats * lam))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rho", type=float, nargs="+", default=[0.1])
    ap.add_argument("--repeats", type=int, nargs="+", default=[1, 3])
    ap.add_argument("--alpha", type=float, default=0.05)
    ap.add_argument("--draws", type=int, default=0,
                    help="also this many traces with the study's ringing in the data (seeds "
                         "0, 1, ...), each fitted by Maxwell + ringing: the mean power over them")
    ap.add_argument("--json", default=None, help="write the results to this file")
    args = ap.parse_args(argv)
    if not all(0 < r < 1 for r in args.rho):
        ap.error(f"--rho must be in (0, 1), got {args.rho}")
    if not 0 < args.alpha < 0.5:
        ap.error(f"--alpha must be in (0, 0.5), got {args.alpha}")
    if args.draws < 0:
        ap.error(f"--draws must be >= 0, got {args.draws}")
    if min(args.repeats) < 1:
        ap.error(f"--repeats must be >= 1, got {args.repeats}")
    out = []
    print(f"AR(1) noise, lag-1 {PHI}, sd {SD:.1%} of the peak force; alpha = {args.alpha} "
          f"(boundary-corrected critical value {stats.chi2.isf(2 * args.alpha, 1):.3f})")
    print("| rho | nested fit | lambda | " + " | ".join(
        f"power, {k} drop{'s' if k > 1 else ''}" for k in args.repeats) + " |")
    print("|---:|---|---:|" + "---:|" * len(args.repeats))
    for rho in args.rho:
        data, peak = noise_free_data(rho)
        for ringing in (False, True):
            lam, res = noncentrality(data, "maxwell", ringing)
            pw = [power(lam, args.alpha, k) for k in args.repeats]
            label = "Maxwell + ringing" if ringing else "Maxwell"
            print(f"| {rho:g} | {label} | {lam:.2f} | "
                  + " | ".join(f"{p:.1%}" for p in pw) + " |")
            out.append({"rho": rho, "ringing": ringing, "lambda": lam,
                        "power": dict(zip(map(str, args.repeats), pw)),
                        "nested_params": {k: float(v) for k, v in res.params.items()},
                        "ndata": int(res.ndata), "peak": peak})
        if args.draws:
            # the data's own ringing: the nested fit's mode has to fit it as well, so it
            # absorbs less of d than on the ringing-free trace (a lambda per draw)
            lams, n_stuck = [], 0
            for k in range(args.draws):
                # the fitted mode starts at the model's contact start, smoothly over two
                # samples: it does not fit the data's ringing exactly, so lambda is the
                # difference of the two fits' whitened chi-squares
                # (the standard solid's fit also from the truth, which made these data:
                # the lower of its two minima)
                d_k, _ = noise_free_data(rho, ring_seed=k)
                truth = {**TRUTHS["standard-solid"], "rho": rho}
                full = min(noncentrality(d_k, "standard-solid", True)[0],
                           noncentrality(d_k, "standard-solid", True, params=truth)[0])
                nested = noncentrality(d_k, "maxwell", True)[0]
                stuck = full > nested
                lams.append(max(nested - full, 0.0))
                n_stuck += stuck
            lams = np.array(lams)
            # k drops: each with its own ringing, lambda the sum of k draws (2000 random
            # k-tuples of the draws)
            rng = np.random.default_rng(0)
            pw = [float(np.mean([power(float(np.sum(rng.choice(lams, k))), args.alpha)
                                 for _ in range(2000)])) for k in args.repeats]
            print(f"| {rho:g} | Maxwell + ringing, the data with the study's ringing "
                  f"({args.draws} draws; lambda median {np.median(lams):.2f}, range "
                  f"{lams.min():.2f}-{lams.max():.2f}; {n_stuck} with the standard solid's "
                  f"fit above Maxwell's, lambda 0 taken) | {np.mean(lams):.2f} (mean) | "
                  + " | ".join(f"{p:.1%}" for p in pw) + " |")
            out.append({"rho": rho, "ringing": "data", "lambda": lams.tolist(),
                        "stuck": n_stuck,
                        "power": dict(zip(map(str, args.repeats), pw))})
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"alpha": args.alpha, "phi": PHI, "sd": SD, "rows": out}, fh, indent=1)


if __name__ == "__main__":
    main()
