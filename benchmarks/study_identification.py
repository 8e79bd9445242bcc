"""Recovery study of the identification: does ``select`` find the true law, and
do the 95 % intervals cover the truth?

Synthetic traces of known truth (``viscoimpact.identify.recovery``: standard
solid, Hunt-Crossley, QLV, power-law damped; 100 g from 50 mm with gravity,
50 kHz; white noise or sensor ringing + AR(1) noise at the level of real
records), analysed like measured traces; per replicate ``select`` over the
candidate families and the intervals of the true family's fit by each method
(default covariance, and the sieve bootstrap every 4th replicate; the profile only
with ``--methods ... profile``: it made 83 % of the time of the second run), each with
every covariance estimator of ``--estimators`` (``ar``: AR sandwich, ``hac``:
Newey-West) on the same fit, so that the comparison is paired; the summary adds
``max`` (the wider of the two: the library's default estimator) and the model named
by each criterion (AICc on N_eff, raw N, AICc/BIC from the AR likelihood) on the same
fits.  Each line also keeps the Jacobian, residuals and solution of the true family's
fit (``linear``), to evaluate other covariance estimators offline.
Replicates go round-robin over the (family, noise) cells, one JSON line each
(appended to ``--out``), so that a partial run covers every cell; the summary
(``--summarize``) reads the file.

    nice -n 19 python benchmarks/study_identification.py --replicates 200 \\
        --family standard-solid hunt-crossley qlv power-law-damped \\
        --noise white ringing --out benchmarks/results/study_identification.jsonl
    nice -n 19 python benchmarks/study_identification.py --replicates 50 \\
        --cells hunt-crossley:ringing qlv:ringing --n-boot 50 --boot-every 5 \\
        --out benchmarks/results/study_identification_v3.jsonl
    python benchmarks/study_identification.py --summarize \\
        --out benchmarks/results/study_identification.jsonl

Every line also records the code that ran: ``accel`` (``"numba"`` or ``"numpy"``,
:func:`viscoimpact._accel.active_path`), ``numba`` (its version), ``commit`` (the HEAD of
the imported package's git tree, ``+dirty`` when its sources differ from it), ``wall``
(seconds of the whole replicate, trace synthesis included) and ``bootstrap`` (whether it
ran).  To run a fixed commit while the work tree changes, check it out beside it and put
it first on the path::

    git worktree add --detach /tmp/study HEAD
    PYTHONPATH=/tmp/study/src nice -n 19 python benchmarks/study_identification.py ...

The first replicate of a fresh checkout includes numba's compilation (minutes); later
processes load numba's cache.  ``--budget`` stops before a replicate that would start after
that many seconds.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import subprocess
import sys
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

from viscoimpact import _accel
from viscoimpact.identify import recovery


def _commit():
    """The commit of the code that runs: the HEAD of the package's git tree (``+dirty`` when its
    sources differ from it), else the HEAD of this script's tree with the package's path."""
    import viscoimpact

    pkg = Path(viscoimpact.__file__).resolve().parent

    def git(*a, cwd):
        return subprocess.run(["git", *a], capture_output=True, text=True, check=True,
                              cwd=cwd).stdout.strip()
    try:
        head = git("rev-parse", "--short", "HEAD", cwd=pkg)
        return head + ("+dirty" if git("status", "--porcelain", "--", ".", cwd=pkg) else "")
    except (OSError, subprocess.CalledProcessError):
        pass
    try:
        return f"{git('rev-parse', '--short', 'HEAD', cwd=Path(__file__).parent)} (script); {pkg}"
    except (OSError, subprocess.CalledProcessError):
        return str(pkg)


def _done(path):
    seen = set()
    if path.exists():
        for line in path.read_text().splitlines():
            try:
                o = json.loads(line)
            except json.JSONDecodeError:
                continue
            seen.add((o["family"], o["noise"], o["seed"], o.get("repeats", 1)))
    return seen


def run(args):
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    seen = _done(out)
    cells = list(itertools.product(args.family, args.noise))
    if args.cells:
        cells = []
        for c in args.cells:
            fam, _, noise = c.partition(":")
            if fam not in recovery.TRUTHS or noise not in recovery.NOISES:
                raise SystemExit(f"--cells {c!r}: expected FAMILY:NOISE with FAMILY in "
                                 f"{', '.join(recovery.TRUTHS)} and NOISE in "
                                 f"{', '.join(recovery.NOISES)}")
            cells.append((fam, noise))
    args.ringing = {"off": False, "on": True, "auto": "auto"}[args.ringing]
    models = None if args.models == ["none"] else (
        "all" if args.models == ["all"] else args.models)
    t_start = time.monotonic()
    # which code ran: recorded in every line (the accelerator path, numba's version, the commit)
    env = {"accel": _accel.active_path(), "numba": _accel.numba_version(), "commit": _commit()}
    print(f"accelerator path {env['accel']} (numba {env['numba']}), commit {env['commit']}",
          file=sys.stderr, flush=True)
    for i, (fam, noise) in itertools.product(range(args.replicates), cells):
        seed = args.seed0 + i
        if (fam, noise, seed, args.repeats) in seen:
            continue
        if args.budget and time.monotonic() - t_start > args.budget:
            print(f"budget of {args.budget:g} s used up", file=sys.stderr)
            break
        methods = [m for m in args.methods if not m.startswith("bootstrap")
                   or (args.boot_every and i % args.boot_every == args.boot_every - 1)]
        t_rep = time.monotonic()
        try:
            rec = recovery.replicate(fam, noise, seed, models=models, methods=methods,
                                     n_boot=args.n_boot, fit_timeout=args.fit_timeout,
                                     interval_timeout=args.interval_timeout,
                                     estimators=args.estimators, ringing=args.ringing,
                                     repeats=args.repeats)
        except (ValueError, RuntimeError) as exc:
            rec = {"family": fam, "noise": noise, "seed": seed, "error": str(exc)}
        rec.update(env, wall=time.monotonic() - t_rep,
                   bootstrap=any(m.startswith("bootstrap") for m in methods))
        with out.open("a") as fh:
            fh.write(json.dumps(rec, default=float) + "\n")
        sel = rec.get("selection", {})
        label = _noise_label(noise, args.repeats)
        print(f"{fam:18s} {label:8s} seed {seed:4d}: best {sel.get('best')!s:24s} "
              f"raw {sel.get('best_raw')!s:24s} covered "
              f"{ {m: all(c.values()) for m, c in rec.get('covered', {}).items()} } "
              f"{rec['wall']:.1f} s", flush=True)


def _wilson(k, n, z=1.96):
    if n == 0:
        return (math.nan, math.nan)
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return c - h, c + h


def _pct(k, n, digits=0):
    """``k/n = p % (lo-hi)`` with the Wilson 95 % range, or ``-``."""
    if not n:
        return "-"
    lo, hi = _wilson(k, n)
    return f"{100 * k / n:.{digits}f} % ({k}/{n}; {100 * lo:.0f}-{100 * hi:.0f})"


def _union(iv, keys):
    """The union (hull) of the intervals of ``keys`` (all present), or None."""
    if not all(isinstance(iv.get(k), dict) for k in keys):
        return None
    return {p: [min(iv[k][p][0] for k in keys), max(iv[k][p][1] for k in keys)]
            for p in iv[keys[0]]}


def _noise_label(noise, repeats):
    """The cell's noise column: ``"ringing"``, or ``"ringing x3"`` for a series of
    three drops fitted jointly (``--repeats 3``)."""
    return noise if int(repeats) == 1 else f"{noise} x{int(repeats)}"


def summarize(args):
    recs = [json.loads(x) for x in Path(args.out).read_text().splitlines() if x.strip()]
    cov = defaultdict(lambda: [0, 0])
    covp = defaultdict(lambda: [0, 0])
    sel = defaultdict(lambda: defaultdict(lambda: [0, 0]))
    reps = defaultdict(int)
    errors = defaultdict(int)
    secs = defaultdict(list)
    wall = defaultdict(list)
    wall_cell = defaultdict(list)
    paths = defaultdict(int)
    redchi = defaultdict(list)
    methods, crits = [], []
    for r in recs:
        cell = (r["family"], _noise_label(r["noise"], r.get("repeats", 1)))
        if "error" in r:
            errors[cell] += 1
            continue
        reps[cell] += 1
        if "wall" in r:
            wall[bool(r.get("bootstrap"))].append(r["wall"])
            wall_cell[cell].append(r["wall"])
        paths[(r.get("accel"), r.get("numba"), r.get("commit"))] += 1
        redchi[cell].append(r["redchi"])
        covered = dict(r["covered"])
        if "covariance" in covered and "covariance_hac" in covered:
            u = _union(r["intervals"], ["covariance", "covariance_hac"])
            # the estimator "max": the wider of the two intervals (same centre)
            covered["max"] = {k: bool(u[k][0] <= v <= u[k][1]) for k, v in r["truth"].items()}
        for m, c in covered.items():
            if m not in methods:
                methods.append(m)
            for k, v in c.items():
                cov[cell + (m,)][0] += bool(v)
                cov[cell + (m,)][1] += 1
                covp[cell + (m, k)][0] += bool(v)
                covp[cell + (m, k)][1] += 1
        for m, sec in r["seconds"].items():
            secs[m].append(sec)
        if "selection" in r:
            picks = r["selection"].get("picks") or {
                "aicc": {"ok": r["selection"]["ok"]}, "aicc_raw": {"ok": r["selection"]["ok_raw"]}}
            for c, v in picks.items():
                if c not in crits:
                    crits.append(c)
                sel[cell][c][0] += bool(v["ok"])
                sel[cell][c][1] += 1
    head = (["truth", "noise", "replicates", "median red. chi2"]
            + [f"select {c}" for c in crits] + [f"coverage {m}" for m in methods])
    L = ["| " + " | ".join(head) + " |", "|" + "---|" * 2 + "---:|" * (len(head) - 2)]
    for cell in sorted(reps):
        row = [cell[0], cell[1], str(reps[cell]), f"{np.median(redchi[cell]):.3g}"]
        row += [_pct(*sel[cell][c]) for c in crits]
        row += [_pct(*cov.get(cell + (m,), [0, 0]), 1) for m in methods]
        L.append("| " + " | ".join(row) + " |")
    for noise in sorted({c[1] for c in reps}):      # pooled over the families
        cells = [c for c in reps if c[1] == noise]
        row = ["all", noise, str(sum(reps[c] for c in cells)), "-"]
        row += [_pct(sum(sel[c][k][0] for c in cells), sum(sel[c][k][1] for c in cells))
                for k in crits]
        row += [_pct(sum(cov[c + (m,)][0] for c in cells),
                     sum(cov[c + (m,)][1] for c in cells), 1) for m in methods]
        L.append("| " + " | ".join(row) + " |")
    L.append("")
    L.append("Per parameter (covered/intervals):")
    for group in sorted({key[:3] for key in covp}):
        L.append(f"    {', '.join(group)}: " + ", ".join(
            f"{key[3]} {covp[key][0]}/{covp[key][1]}" for key in sorted(covp)
            if key[:3] == group))
    L.append("Median seconds per replicate step: " + ", ".join(
        f"{m} {np.median(v):.2f}" for m, v in sorted(secs.items())))
    for b, v in sorted(wall.items()):
        L.append(f"Wall seconds per replicate {'with' if b else 'without'} bootstrap: "
                 f"median {np.median(v):.1f}, mean {np.mean(v):.1f}, max {np.max(v):.1f} "
                 f"(n = {len(v)})")
    if wall_cell:
        L.append("Mean wall seconds per replicate by cell: " + ", ".join(
            f"{c[0]}/{c[1]} {np.mean(v):.1f}" for c, v in sorted(wall_cell.items())))
        tot = sum(np.mean(v) for v in wall_cell.values()) * 200
        L.append(f"200 replicates of each of these {len(wall_cell)} cells at these means: "
                 f"{tot / 3600:.1f} h of one process")
    if any(k != (None, None, None) for k in paths):
        L.append("Code that ran (accelerator, numba, commit): " + ", ".join(
            f"{k}: {n}" for k, n in paths.items()))
    if errors:
        L.append("Errors: " + ", ".join(f"{c}: {n}" for c, n in errors.items()))
    print("\n".join(L))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--replicates", type=int, default=200)
    ap.add_argument("--family", nargs="+", default=list(recovery.TRUTHS),
                    choices=list(recovery.TRUTHS))
    ap.add_argument("--noise", nargs="+", default=list(recovery.NOISES),
                    choices=list(recovery.NOISES))
    ap.add_argument("--cells", nargs="+", default=None,
                    help="FAMILY:NOISE cells instead of --family x --noise")
    ap.add_argument("--methods", nargs="+", default=["covariance", "bootstrap"],
                    choices=["covariance", "profile", "bootstrap", "bootstrap_full", "mcmc"],
                    help="interval methods (default covariance and bootstrap: the profile "
                         "made 83 %% of the time of the v2 run; add it when wanted)")
    ap.add_argument("--estimators", nargs="+", default=["ar", "hac"],
                    choices=["ar", "hac", "max"],
                    help="covariance estimators each method is evaluated with, on the same "
                         "fit (keys 'method' and 'method_hac')")
    ap.add_argument("--interval-timeout", type=float, default=60.0,
                    help="time budget of each interval computation [s]")
    ap.add_argument("--models", nargs="+", default=["all"],
                    help="candidates of select ('all', 'none' or family names)")
    ap.add_argument("--n-boot", type=int, default=100)
    ap.add_argument("--boot-every", type=int, default=4,
                    help="bootstrap only in every k-th replicate (the k-th, 2k-th...: it costs n-boot "
                         "refits)")
    ap.add_argument("--fit-timeout", type=float, default=60.0)
    ap.add_argument("--ringing", default="off", choices=["off", "on", "auto"],
                    help="the ringing option of every fit (identify.ringing; default off)")
    ap.add_argument("--seed0", type=int, default=0)
    ap.add_argument("--repeats", type=int, default=1,
                    help="drops per replicate, fitted jointly (recovery.replicate: a series of "
                         "repeats at one height; default 1)")
    ap.add_argument("--budget", type=float, default=0.0, help="stop after this many seconds")
    ap.add_argument("--out", default="benchmarks/results/study_identification.jsonl")
    ap.add_argument("--summarize", action="store_true")
    args = ap.parse_args(argv)
    if args.repeats < 1:
        ap.error(f"--repeats must be >= 1, got {args.repeats}")
    if args.summarize:
        summarize(args)
    else:
        run(args)


if __name__ == "__main__":
    main()
