"""``viscoimpact fit FILE...``: a model -- or the best of several -- fitted to one or
several measured traces, with intervals that hold on correlated residuals.

::

    viscoimpact fit h25.csv h50.csv h100.csv --m 0.1 --h0 0.025 0.05 0.1 \\
        --model hunt-crossley --linearity
    viscoimpact fit drop.csv --m 0.1 --v0 0.99 --model auto --json
    viscoimpact fit raw/*.lvm --rig rig.toml --model auto --interval profile --report out/

Each file is read and analysed as by ``analyze`` (the options of :mod:`._trace`;
with ``--rig`` a raw recording through :func:`viscoimpact.lab.analyze_recording`,
:mod:`._fit_data`); the parameter options are :mod:`._fit_options`; one model is
:func:`viscoimpact.identify.fit`, several (``--model auto`` or a list)
:func:`viscoimpact.identify.select`; the output (text, JSON, ``--plot``,
``--report``) is :mod:`._fit_output`.
"""

from __future__ import annotations

import argparse

from ._common import add_verbose, count
from ._trace import add_trace_options, named_arg

__all__ = ["add_parser", "run"]


_FIT_EPILOG = """\
Each FILE is analysed as by 'viscoimpact analyze' (same column and unit
options); the model is fitted to the force histories of all files jointly
(shared parameters, one time shift per file).  Give one --h0 (or --v0) per
file, or one for all.  --linearity also fits every file separately and
tests (F-test of nested least squares) whether one set of parameters
explains all drop heights, telling scatter between repeats at one height
from a change of the parameters with the impact energy.

models: kelvin-voigt, maxwell, standard-solid, hertz, hunt-crossley,
        nonlinear-kelvin-voigt, power-law-damped, qlv
  --model auto fits every family, a comma-separated list those: they are
  ranked by AICc (--criterion; default from the likelihood of the residuals
  under their AR model), with Akaike weights, residual diagnostics and (two or
  more files) the linearity verdict; the model named is the best one, or one
  nested with it within 2 whose extra parameters the intervals do or do not
  support (the reason says which and why).

sensor ringing (--ringing auto|on|off): the damped oscillation of a few kHz that
  the contact excites in the sensor is fitted as a nuisance term of each file
  (ringing_cos, ringing_sin [N], ringing_freq [Hz], ringing_zeta), so that the
  residuals are noise; auto (default) keeps it where it lowers the AICc by more
  than 10 (docs/identification.md).

parameters (repeatable; values in SI units, or with a unit: "3e6 N/m"):
  --fix NAME=VALUE    hold a parameter at a value (not fitted)
  --bounds NAME=LO:HI search it between LO and HI
  --start NAME=VALUE  start the search there
  with several models a NAME applies to the models that have it.

intervals (--interval, --level, default covariance at 0.95): covariance
  (sandwich under an AR model of the residuals), profile (profile
  likelihood), bootstrap (sieve bootstrap of the AR residuals, --n-boot
  refits; --refit full reruns the whole fit on each), mcmc (emcee, --steps).
  Parameters at a bound or not identifiable are flagged, with the combination
  the data do fix where there is one.

raw recordings (--rig RIG.toml): FILE... are LVM, TDMS or CSV files in volts,
  read, calibrated and analysed as by 'viscoimpact analyze --rig'; the impact
  velocity comes from the record unless --v0 or --h0 is given.

output: a report per fit (text), or --json one object: 'ranking' (best
  first by the criterion: model, params, aicc, bic, redchi, weight),
  'best', 'reason', 'intervals' {param: [lo, hi]} of the model named, with
  'interval_method' and 'level', 'flags', 'linearity', 'fit'; --plot DIR a
  figure per file (data, fit, residuals) and ranking.png; --report DIR an
  HTML page (index.html) with all of it.

examples:
  viscoimpact fit h25.csv h50.csv h100.csv --m 0.1 --h0 0.025 0.05 0.1 \\
      --model kelvin-voigt --linearity
  viscoimpact fit drop.csv --m 0.1 --v0 0.99 --model auto --json
  viscoimpact fit drop.csv --m 0.1 --v0 0.99 --model standard-solid,qlv \\
      --bounds "tau=0.05 ms:5 ms" --fix n=1.5 --interval profile --plot figs
  viscoimpact fit raw/drop_*.lvm --rig rig.toml --model auto --report out
"""


def add_parser(subparsers):
    """Add ``fit`` to the sub-commands of ``viscoimpact``."""
    ft = subparsers.add_parser(
        "fit", help="fit a model (or choose among several) to measured traces",
        description="Least-squares fit of a viscoimpact model to the force histories of "
                    "one or\nseveral drop-test traces (shared parameters), or model "
                    "selection among\nseveral (--model auto), with intervals that hold on "
                    "correlated residuals,\nflags, AICc/BIC and Akaike weights, and a "
                    "linearity test across drop heights.",
        epilog=_FIT_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    ft.add_argument("files", nargs="+", metavar="FILE",
                    help="the traces (CSV); with --rig raw recordings (LVM, TDMS, CSV)")
    add_trace_options(ft, lab=True)
    v = ft.add_argument_group("impact velocities (one per file, or one for all; with --rig "
                              "optional: from the record)")
    vv = v.add_mutually_exclusive_group()
    vv.add_argument("--v0", type=named_arg("v0", "m/s"), nargs="+", metavar="V",
                    help="impact velocities [m/s]")
    vv.add_argument("--h0", type=named_arg("h0", "m"), nargs="+", metavar="H",
                    help="drop heights [m]")
    m = ft.add_argument_group("model and parameters")
    m.add_argument("--model", default="kelvin-voigt", metavar="MODEL",
                   help="a model family, a comma-separated list, or auto (every family); "
                        "default kelvin-voigt")
    m.add_argument("--fix", action="append", default=None, metavar="NAME=VALUE",
                   help="hold parameter NAME at VALUE (repeatable)")
    m.add_argument("--bounds", action="append", default=None, metavar="NAME=LO:HI",
                   help="search parameter NAME within [LO, HI] (repeatable)")
    m.add_argument("--start", action="append", default=None, metavar="NAME=VALUE",
                   help="starting value of parameter NAME (repeatable)")
    m.add_argument("--criterion", choices=("aicc", "bic", "aic", "aicc_ar", "bic_ar"),
                   default="aicc_ar",
                   help="ranking criterion of several models (default aicc_ar: from the "
                        "likelihood of the residuals under their AR model, as bic_ar; aicc, "
                        "bic, aic: on the effective number of residuals)")
    m.add_argument("--g0-candidates", action="store_true",
                   help="with several models: also fit each with g = 0 during contact "
                        "(candidates '<model>, g=0')")
    m.add_argument("--separation", choices=("force", "overlap"), default="force",
                   help="separation convention of the model (default force)")
    m.add_argument("--fit-on", choices=("force", "displacement", "both"), default="force",
                   help="residuals: force (default), displacement or both")
    m.add_argument("--window", type=named_arg("window", "s"), nargs=2, default=None,
                   metavar=("T0", "T1"),
                   help="analyse and fit the samples between T0 and T1 [s] of each file")
    m.add_argument("--ringing", choices=("auto", "on", "off"), default="auto",
                   help="fit the sensor ringing of each file's force as a nuisance term (a "
                        "damped mode from the contact start): auto (default) keeps it where "
                        "it lowers the AICc by more than 10, on always, off never")
    m.add_argument("--linearity", action="store_true",
                   help="also test one model for all files against one per file (with "
                        "several models: made for the best linear one whenever there are "
                        "two or more files)")
    m.add_argument("--alpha", type=named_arg("alpha", "-"), default=None, metavar="A",
                   help="significance level of the linearity test, 0 < A < 1 (default 0.05)")
    m.add_argument("--timeout", type=named_arg("timeout", "s"), default=600.0, metavar="S",
                   help="time budget [s] of the fits (shared by all of them): each stops "
                        "after its share with the best parameters so far, and says so; the "
                        "intervals have a budget of the same length (default 600 s)")
    i = ft.add_argument_group("intervals")
    i.add_argument("--interval", choices=("covariance", "profile", "bootstrap", "mcmc"),
                   default="covariance", help="interval method (default covariance)")
    i.add_argument("--covariance", choices=("ar", "hac", "max"), default=None,
                   help="covariance estimator of the intervals: ar (sandwich under the AR "
                        "model of the residuals), hac (Newey-West, fixed-b quantiles) or "
                        "max (each variance the larger of the two); "
                        "default the library's (docs/identification.md section 8)")
    i.add_argument("--level", type=named_arg("level", "-"), default=0.95, metavar="L",
                   help="confidence level, 0 < L < 1 (default 0.95)")
    i.add_argument("--n-boot", type=count("n-boot", 10), default=None, metavar="N",
                   help="bootstrap refits (--interval bootstrap; default 200)")
    i.add_argument("--refit", choices=("local", "full"), default=None,
                   help="what refits each bootstrap sample (--interval bootstrap): local "
                        "(from the best fit; default) or full (the whole fit, its starts "
                        "and restarts: it sees the fit's jumps between minima with a "
                        "ringing; n-boot times the fit's time)")
    i.add_argument("--steps", type=count("steps", 20), default=None, metavar="N",
                   help="MCMC steps (--interval mcmc; default 600)")
    i.add_argument("--seed", type=count("seed", 0), default=None, metavar="N",
                   help="seed of the bootstrap or the MCMC (default: not reproducible)")
    r = ft.add_argument_group("raw recordings")
    r.add_argument("--rig", default=None, metavar="RIG.toml",
                   help="the rig file (docs/lab.md): FILE... are then raw recordings")
    r.add_argument("--filter", action="append", default=None, metavar="SPEC",
                   help="with --rig: CFC1000, CFC600, lowpass:5kHz, none (both channels; "
                        "force=SPEC or acceleration=SPEC for one; repeatable); default the "
                        "rig's")
    r.add_argument("--bounce", type=count("bounce", 0), default=None, metavar="N",
                   help="with --rig: fit contact N (0: the first impact, the default; 1: "
                        "the first bounce)")
    o = ft.add_argument_group("output")
    o.add_argument("--json", action="store_true", help="print one JSON object (SI units)")
    o.add_argument("--plot", default=None, metavar="DIR",
                   help="write a figure per file (data, fit, residuals) and, with several "
                        "models, ranking.png into DIR")
    o.add_argument("--report", default=None, metavar="DIR",
                   help="write an HTML report (index.html, figures, results.json) into DIR")
    add_verbose(o)
    ft.set_defaults(func=run)
    return ft


# ---------------------------------------------------------------------------
# running


def _checks(args):
    """The checks that need no file: one line, exit status 2, before any work."""
    n = len(args.files)
    if args.linearity and n < 2:
        raise ValueError("--linearity needs at least two files (one per drop height)")
    if args.alpha is not None:
        if not args.linearity and args.model.strip().lower() != "auto" and "," not in args.model:
            raise ValueError(f"--alpha {args.alpha:g} is the significance level of the "
                             f"linearity test: give --linearity too (or leave --alpha out)")
        if not 0.0 < args.alpha < 1.0:
            raise ValueError(f"--alpha must be a significance level between 0 and 1 "
                             f"(exclusive), e.g. 0.05, got {args.alpha:g}")
    if args.g0_candidates and args.model.strip().lower() != "auto" and "," not in args.model:
        raise ValueError("--g0-candidates applies to several models (--model auto or a list)")
    if not 0.0 < args.level < 1.0:
        raise ValueError(f"--level must be a confidence level between 0 and 1 (exclusive), "
                         f"e.g. 0.95, got {args.level:g}")
    for opt, meth in (("n_boot", "bootstrap"), ("refit", "bootstrap"), ("steps", "mcmc")):
        if getattr(args, opt) is not None and args.interval != meth:
            raise ValueError(f"--{opt.replace('_', '-')} applies to --interval {meth} only")
    if args.seed is not None and args.interval not in ("bootstrap", "mcmc"):
        raise ValueError("--seed applies to --interval bootstrap or mcmc only")


def _interval_options(args):
    opts = {"timeout": args.timeout}
    if args.covariance is not None:
        opts["estimator"] = args.covariance
    if args.n_boot is not None:
        opts["n_boot"] = args.n_boot
    if args.refit is not None:
        opts["refit"] = args.refit
    if args.steps is not None:
        opts["steps"] = args.steps
    if args.seed is not None:
        opts["seed"] = args.seed
    return opts


def run(args, stdout):
    """``viscoimpact fit FILE ...``: print the fit report or the selection (or
    JSON), write ``--plot`` and ``--report``; return the exit status."""
    from .. import identify
    from ._fit_data import load_traces
    from ._fit_options import candidates, parameter_options
    from ._fit_output import check_outputs, emit
    from ._lab import expand_files
    _checks(args)
    mode, fams = candidates(args.model)
    fixed, bounds, start = parameter_options(fams, args.fix, args.bounds, args.start)
    files = expand_files(args.files) if args.rig is not None else list(args.files)
    check_outputs(args, files)
    alpha = 0.05 if args.alpha is None else args.alpha
    analyses, sources, rig = load_traces(args, files)
    n = len(analyses)
    opts = dict(fit_on=args.fit_on, separation=args.separation, fixed=fixed or None,
                bounds=bounds or None, params=start or None, intervals=args.interval,
                level=args.level, interval_options=_interval_options(args),
                ringing={"auto": "auto", "on": True, "off": False}[args.ringing])
    if mode == "single":
        # --timeout is the budget of the command: with --linearity it is shared by the
        # joint fit and the n separate ones (each stops after its share)
        share = args.timeout / (n + 1) if args.linearity else args.timeout
        res = identify.fit(fams[0], analyses, timeout=share, **opts)
        lt = None
        if args.linearity:
            lopts = {k: v for k, v in opts.items()
                     if k not in ("intervals", "level", "interval_options")}
            lt = identify.linearity_test(analyses, fams[0], alpha=alpha, joint=res,
                                         timeout=share, **lopts)
        outcome = {"mode": mode, "fit": res, "selection": None, "linearity": lt}
    else:
        sel = identify.select(analyses, [f.name for f in fams], criterion=args.criterion,
                              g="both" if args.g0_candidates else "data",
                              alpha=alpha, timeout=args.timeout, **opts)
        outcome = {"mode": mode, "fit": sel.best_fit, "selection": sel,
                   "linearity": sel.linearity}
    outcome.update(files=files, sources=sources, rig=rig, fixed=fixed, bounds=bounds,
                   start=start, models=[f.name for f in fams])
    return emit(args, outcome, stdout)
