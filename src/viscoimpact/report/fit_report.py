"""The HTML report of a fit or a model selection (``viscoimpact fit ... --report DIR``).

:func:`write_report` writes, into the output folder,

* ``index.html``: the page -- the ranking of the candidates (criterion, delta,
  Akaike weight, reduced chi-square, lag-1 autocorrelation of the residuals,
  parameters, flags), the model named and why, the intervals of its fitted
  parameters at the stated level with the method, the flags (at a bound, not
  identifiable) and the combinations the data do fix, the fixed parameters, the
  linearity verdict, the impact velocity of each file and where it came from,
  the figures (:mod:`.fit_plots`) and the full fit report;
* ``figures/*.png``: a figure per trace and the ranking chart;
* ``results.json``: the JSON object of ``fit --json``.

Every file is written to a temporary and renamed into place together, the page
last; a stale ``index.html`` is removed first, so a run that fails leaves no page
that looks complete.  The head of the page is the one of the ``reproduce`` and
``analyze --report`` pages (:mod:`.page`, :mod:`.lab_report`): the same style and
the same load check (script errors, ``console.error`` and broken images recorded
in ``data-*`` attributes of ``<html>``, read by the browser test).
"""

from __future__ import annotations

import html
import json
import math

from .._files import PendingOutputs
from .._version import __version__
from .lab_report import _HEAD, _STYLE

__all__ = ["write_report", "report_html"]


def _e(x):
    return html.escape(str(x))


def _n(x, digits=5):
    try:
        v = float(x)
    except (TypeError, ValueError):
        return _e(x)
    if math.isnan(v):
        return "&ndash;"
    if math.isinf(v):
        return "&infin;" if v > 0 else "&minus;&infin;"
    return _e(f"{v:.{digits}g}")


def _ranking_html(results):
    crit = {"aicc": "AICc", "aic": "AIC", "bic": "BIC"}.get(results["criterion"],
                                                           results["criterion"])
    head = (f"<tr><th>#</th><th>model</th><th>p</th><th>{crit}</th><th>&Delta;{crit}</th>"
            "<th>Akaike weight</th><th>BIC</th><th>reduced &chi;<sup>2</sup></th>"
            "<th>lag-1 acf</th><th>parameters (SI)</th><th>flags</th></tr>")
    rows = []
    for i, r in enumerate(results["ranking"], 1):
        best = " class='good'" if r["model"] == results["best"] else ""
        ps = ", ".join(f"{_e(k)} = {_n(v)}" for k, v in r["params"].items())
        rows.append(f"<tr><td>{i}</td><td{best}><b>{_e(r['model'])}</b></td>"
                    f"<td class='num'>{r.get('nvarys', '')}</td>"
                    f"<td class='num'>{_n(r[results['criterion']], 7)}</td>"
                    f"<td class='num'>{_n(r.get('delta'), 4)}</td>"
                    f"<td class='num'>{_n(r.get('weight'), 3)}</td>"
                    f"<td class='num'>{_n(r.get('bic'), 7)}</td>"
                    f"<td class='num'>{_n(r.get('redchi'), 4)}</td>"
                    f"<td class='num'>{_n(r.get('rho1'), 3)}</td><td>{ps}</td>"
                    f"<td>{'; '.join(_e(f) for f in r.get('flags') or []) or '&ndash;'}</td></tr>")
    for m, msg in (results.get("failed") or {}).items():
        rows.append(f"<tr><td></td><td>{_e(m)}</td><td class='fail' colspan='9'>not fitted: "
                    f"{_e(msg)}</td></tr>")
    neff = results.get("n_eff")
    note = (f"The criteria use the effective number of residuals N<sub>eff</sub> = "
            f"{_n(neff, 4)} of N = {results['ndata']} (correlated residuals carry the "
            f"information of fewer independent ones)." if results.get("effective_n") else
            f"N = {results['ndata']} residuals.")
    return ("<div class='wide'><table>" + head + "\n" + "\n".join(rows) + "</table></div>"
            f"<p class='meta'>{note}</p>")


def _intervals_html(res, results):
    head = ("<tr><th>parameter</th><th>value</th><th>lower</th><th>upper</th><th>unit</th>"
            "<th>standard error</th><th>flags</th></tr>")
    rows = []
    for k, (lo, hi) in results["intervals"].items():
        flags = results["flags"].get(k) or []
        cls = " class='bad'" if flags else ""
        rows.append(f"<tr><td>{_e(k)}</td><td class='num'>{_n(res.params.get(k), 7)}</td>"
                    f"<td class='num'>{_n(lo, 6)}</td><td class='num'>{_n(hi, 6)}</td>"
                    f"<td>{_e(res._units.get(k, ''))}</td>"
                    f"<td class='num'>{_n(res.stderr.get(k), 3)}</td>"
                    f"<td{cls}>{'; '.join(_e(f) for f in flags) or '&ndash;'}</td></tr>")
    for k, v in results["fixed"].items():
        rows.append(f"<tr><td>{_e(k)}</td><td class='num'>{_n(v, 7)}</td><td colspan='2'>fixed "
                    f"(--fix): not fitted</td><td>{_e(res._units.get(k, ''))}</td><td></td>"
                    f"<td></td></tr>")
    out = [f"<p>{_n(100 * results['level'], 4)} % intervals by <b>"
           f"{_e(results['interval_method'])}</b>.</p>",
           "<table>" + head + "\n" + "\n".join(rows) + "</table>"]
    if results["combinations"]:
        out.append("<p>Identifiable combinations (parameters correlated beyond 0.99: what the "
                   "data do fix):</p><ul>" + "".join(
                       f"<li><code>{_e(c['expression'])}</code> = {_n(c['value'], 6)} "
                       f"(&plusmn; {_n(100 * c['relative_error'], 3)} %)</li>"
                       for c in results["combinations"]) + "</ul>")
    return "\n".join(out)


def _v0_html(results):
    rows = "".join(f"<tr><td>{_e(s['file'])}</td><td class='num'>{_n(s['v0'], 6)}</td>"
                   f"<td class='num'>{_n(s.get('v0_sd', 0.0), 2)}</td><td>{_e(s['route'])}"
                   f"</td></tr>" for s in results["v0"])
    note = ""
    vp = results.get("v0_propagated")
    if vp:
        note = ("<p>The standard uncertainty of v0 is propagated into the intervals (v0 is "
                "fixed in the fit); its share of each parameter's variance: "
                + ", ".join(f"{_e(k)} {100 * f:.3g} %" for k, f in vp.get("share", {}).items()
                            if isinstance(f, (int, float)))
                + ".</p>")
    return ("<table><tr><th>file</th><th>v0 [m/s]</th><th>sd [m/s]</th><th>from</th></tr>"
            + rows + "</table>" + note)


def _residuals_html(res):
    dg = res.diagnostics
    if not dg:
        return ""
    return (f"<p>Residuals of {_e(res.family)}: lag-1 autocorrelation {_n(dg.get('rho1'), 4)}, "
            f"Durbin&ndash;Watson {_n(dg.get('durbin_watson'), 4)}, AR({_e(dg.get('ar_order'))})"
            f" noise model, effective N = {_n(dg.get('n_eff'), 4)} of {res.ndata}.</p>")


def report_html(res, results, figures, *, names):
    """The page; ``figures``: the PNG names in ``figures/`` (traces, then the ranking)."""
    fit_figs = [f for f in figures if f != "ranking.png"]
    body = [f"<h1>Fit of {len(names)} trace{'s' if len(names) != 1 else ''}: "
            f"{_e(results['best'])}</h1>",
            f"<p class='meta'>Generated by <code>viscoimpact fit</code> (viscoimpact "
            f"{_e(__version__)}). Files: {_e(', '.join(names))}. Candidates: "
            f"{_e(', '.join(results['models']))}. Data: <a href='results.json'>results.json</a> "
            f"(SI units, the object of <code>fit --json</code>).</p>",
            "<h2>Model ranking</h2>", _ranking_html(results),
            f"<p><b>Named: {_e(results['best'])}</b> &mdash; {_e(results['reason'])}</p>"]
    if "ranking.png" in figures:
        body.append("<figure><img src='figures/ranking.png' alt='Akaike weights and delta "
                    "criterion of the candidates'><figcaption>Akaike weight of each candidate "
                    "and its distance to the best by the criterion (logarithmic; the dashed "
                    "line is a distance of 2, below which two models are not told apart)."
                    "</figcaption></figure>")
    body += [f"<h2>Intervals of {_e(results['best'])}</h2>", _intervals_html(res, results),
             _residuals_html(res),
             "<h2>Linearity across the traces</h2>", f"<p>{_e(results['linearity_verdict'])}</p>",
             "<h2>Impact velocities</h2>", _v0_html(results),
             "<h2>Data and fit</h2>"]
    for f, name in zip(fit_figs, names):
        body.append(f"<figure><img src='figures/{_e(f)}' alt='data, fit and residuals of "
                    f"{_e(name)}'><figcaption>{_e(name)}: the measured force and the fitted "
                    f"{_e(results['best'])} (dashed: the next model of the ranking); below, "
                    f"the residual data &minus; fit [N] with the band of two noise standard "
                    f"deviations.</figcaption></figure>")
    body.append("<h2>Fit report</h2><details open><summary>the report of the fit of the "
                "model named</summary><pre>" + _e(res.report()) + "</pre></details>")
    warn = results["fit"].get("warnings") or []
    if warn:
        body.append("<h3>Warnings</h3><ul class='warn'>" + "".join(f"<li>{_e(w)}</li>"
                                                               for w in warn) + "</ul>")
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
            f"<title>viscoimpact: fit</title>\n{_HEAD}{_STYLE}</style>\n</head>\n"
            "<body>\n" + "\n".join(body) + "\n</body>\n</html>\n")


def write_report(res, out_dir, *, names, results, selection=None, option="--report"):
    """Write the report of the fit ``res`` (the model named) into ``out_dir``
    (created).

    Parameters
    ----------
    res : FitResult
    out_dir : str or Path
    names : list of str
        The files of the traces, in the order of the fit.
    results : dict
        The JSON object of ``fit --json`` (``ranking``, ``best``, ``reason``,
        ``intervals``, ``flags``, ...), written as ``results.json``.
    selection : Selection, optional
        The model selection (the ranking chart and the runner-up in the figures).
    option : str
        The option named in errors.

    Returns
    -------
    Path
        ``index.html``.

    Raises
    ------
    ValueError
        The folder cannot be created or written (naming ``option``).
    """
    from .fit_plots import make_folder, save_figures
    out = make_folder(out_dir, option, "figures")
    for stale in ("index.html", "results.json"):
        if (out / stale).is_file() or (out / stale).is_symlink():
            (out / stale).unlink()
    with PendingOutputs() as po:
        figures = save_figures(res, out / "figures", po, names=names, selection=selection,
                               option=option)
        with po.open(out / "results.json", option, encoding="utf-8") as fh:
            json.dump(results, fh, indent=1, allow_nan=False)
        with po.open(out / "index.html", option, encoding="utf-8") as fh:
            fh.write(report_html(res, results, figures, names=names))
    return out / "index.html"
