"""What ``viscoimpact fit`` prints and writes: the text report or the JSON object,
``--plot DIR`` (:mod:`viscoimpact.report.fit_plots`) and ``--report DIR``
(:mod:`viscoimpact.report.fit_report`).

The JSON object (SI units; NaN and infinities are ``null``):

``files``, ``models`` (the candidates), ``mode`` (``single``, ``list``, ``auto``),
``criterion``; ``ranking`` -- best first by the criterion, each ``{model, params,
aicc, bic, redchi, weight, delta, nvarys, chisqr, rho1, n_eff, flags, ...}``;
``best`` (the model named) and ``reason``; ``intervals`` ``{param: [lo, hi]}`` of
every fitted parameter of the model named, at ``level``, by ``interval_method``;
``flags`` (``{param: [text]}``: at a bound, not identifiable), ``combinations``
(what the data fix of correlated parameters), ``fixed`` (``{param: value}``,
not fitted), ``linearity`` (the test's object or null) and ``linearity_verdict``;
``v0`` (per file: value, sd, route); ``v0_propagated`` (null, or the v0 sd of each
trace and its share of each parameter's variance: propagated into the intervals); ``fit`` (the full result of the model named,
:meth:`FitResult.to_dict`); ``failed`` (candidates that could not be fitted).
"""

from __future__ import annotations

import json
import math

from ._common import check_not_input, json_value

__all__ = ["check_outputs", "result_object", "emit"]


def check_outputs(args, files):
    """``--plot`` and ``--report`` folders checked before any work (one line, exit 2)."""
    from ._lab import _check_dir
    for opt in ("plot", "report"):
        path = getattr(args, opt)
        if path is not None:
            _check_dir(path, f"--{opt}")
            check_not_input(path, f"--{opt}", files)
            try:
                import matplotlib  # noqa: F401
            except ImportError:
                raise ValueError(f"--{opt} needs matplotlib, which is not installed: pip "
                                 f"install 'viscoimpact[plot]'") from None


def _single_row(res):
    return {"model": res.family, "family": res.family, "gravity": "data",
            "params": dict(res.model_params), "nvarys": res.nvarys, "chisqr": res.chisqr,
            "redchi": res.redchi, "aic": res.aic, "aicc": res.aicc, "bic": res.bic,
            "delta": 0.0, "weight": 1.0, "rho1": res.diagnostics.get("rho1", math.nan),
            "n_eff": res.diagnostics.get("n_eff", math.nan), "success": bool(res.success),
            "flags": sorted({f"{k}: {v[0]}" for k, v in res.flags.items()})}


def _verdict(outcome):
    lt = outcome["linearity"]
    if lt is not None:
        return lt.verdict
    n = len(outcome["files"])
    if n < 2:
        return "not tested: one trace (the linearity test needs two or more)"
    if outcome["mode"] == "single":
        return "not tested (give --linearity)"
    return "not tested: no linear model among the candidates was fitted"


def result_object(outcome):
    """The JSON object of ``fit`` (plain Python, JSON-safe)."""
    res, sel = outcome["fit"], outcome["selection"]
    fam_names = set(res.params) - set(res.varied)
    obj = {"files": list(outcome["files"]), "mode": outcome["mode"],
           "models": list(outcome["models"])}
    if sel is not None:
        d = sel.to_dict()
        obj.update(criterion=d["criterion"], effective_n=d["effective_n"], n_eff=d["n_eff"],
                   ndata=d["ndata"], ranking=d["ranking"], best=d["best"], reason=d["reason"],
                   failed=d["failed"])
    else:
        obj.update(criterion="aicc", effective_n=False, n_eff=res.diagnostics.get("n_eff"),
                   ndata=res.ndata, ranking=[_single_row(res)], best=res.family,
                   reason=f"the only model fitted (--model {res.family})", failed={})
    obj.update(
        intervals={k: [lo, hi] for k, (lo, hi) in res.intervals.items()},
        interval_method=res.interval_method, level=res.level,
        flags={k: list(v) for k, v in res.flags.items()},
        combinations=[dict(c) for c in res.combinations],
        fixed={k: res.params[k] for k in res.params if k in fam_names},
        bounds={k: list(res.bounds[k]) for k in res.varied},
        linearity=None if outcome["linearity"] is None else outcome["linearity"].to_dict(),
        linearity_verdict=_verdict(outcome),
        v0=[dict(s) for s in outcome["sources"]],
        v0_propagated=res.diagnostics.get("v0_propagated"),
        fit=res.to_dict())
    return json_value(_plain(obj))


def _plain(v):
    """numpy arrays in ``v`` as lists (json_value does the scalars)."""
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if hasattr(v, "tolist") and hasattr(v, "ndim") and v.ndim > 0:
        return v.tolist()
    return v


def _text(outcome):
    from ._fit_data import v0_note
    res, sel = outcome["fit"], outcome["selection"]
    out = []
    if outcome["rig"] is not None:
        out.append(f"Recordings with the rig {outcome['rig'].path or '(in memory)'}: "
                   + v0_note(outcome["sources"]))
        out.append("")
    if sel is not None:
        out += [str(sel), "", f"[[Best model: {sel.best}]]"]
    out.append(res.report())
    v0p = res.diagnostics.get("v0_propagated")
    if v0p:
        out.append("v0 standard uncertainty propagated into the intervals (v0 is fixed in the "
                   "fit; its share of each variance): " + ", ".join(
                       f"{k} {100 * f:.3g} %" for k, f in v0p.get("share", {}).items()))
    if sel is None and (outcome["linearity"] is not None or len(outcome["files"]) > 1):
        # (a selection prints its linearity verdict in its own summary)
        out += ["", "[[Linearity across drop heights]]", "    " + _verdict(outcome)]
    return "\n".join(out)


def _write(args, outcome, obj):
    names = [str(f) for f in outcome["files"]]
    if args.plot is not None:
        from ..report.fit_plots import plot_fits
        plot_fits(outcome["fit"], args.plot, names=names, selection=outcome["selection"],
                  option="--plot")
    if args.report is not None:
        from ..report.fit_report import write_report
        write_report(outcome["fit"], args.report, names=names,
                     selection=outcome["selection"], results=obj, option="--report")


def emit(args, outcome, stdout):
    """Write ``--plot``/``--report``, print the text or the JSON; exit status 0."""
    obj = result_object(outcome)
    _write(args, outcome, obj)
    if args.json:
        print(json.dumps(obj, indent=2, allow_nan=False), file=stdout)
        return 0
    print(_text(outcome), file=stdout)
    for opt, what in (("plot", "figures"), ("report", "report")):
        if getattr(args, opt) is not None:
            print(f"{what} written to {getattr(args, opt)}", file=stdout)
    return 0
