r"""Figures of a fit (``viscoimpact fit ... --plot DIR`` and ``--report DIR``).

:func:`draw_trace` draws one trace of a :class:`~viscoimpact.identify.FitResult` on
a matplotlib :class:`~matplotlib.figure.Figure` (no pyplot, no backend change):
the measured force [N] against the time from the fitted contact start [ms], the
fitted model's force (and, with a :class:`~viscoimpact.identify.Selection`, the
runner-up's, dashed), and below it the residual, data minus fit [N], with the
band of two noise standard deviations of the trace (the fit's weights) and the
lag-1 autocorrelation of the residuals.

:func:`draw_ranking` draws the ranking of a selection: the Akaike weight of each
candidate and its distance to the best by the criterion
(:math:`\Delta\mathrm{AICc}`, logarithmic axis from 0.1).

:func:`plot_fits` writes them as PNGs (``fit_<file>.png`` per trace, and
``ranking.png`` for a selection), complete or absent
(:class:`viscoimpact._files.PendingOutputs`).
"""

from __future__ import annotations

import math
import os
import re
from pathlib import Path

import numpy as np

from .._files import PendingOutputs

__all__ = ["draw_trace", "draw_ranking", "plot_fits", "save_figures", "make_folder",
           "trace_figure_name", "FIGSIZE", "DPI"]

#: Size [in] of a trace's figure and of the ranking chart, and their resolution [dpi].
FIGSIZE = (8.0, 6.0)
RANKING_SIZE = (8.0, 4.5)
DPI = 80


def trace_figure_name(name, index=None):
    """The PNG of a trace: ``fit_`` and its file name with unsafe characters
    replaced (``h25.csv`` -> ``fit_h25_csv.png``), its index first if given."""
    stem = re.sub(r"[^A-Za-z0-9._-]+", "_", os.path.basename(str(name)))
    stem = stem.replace(".", "_").strip("_") or "trace"
    return (f"{index:03d}_" if index is not None else "") + "fit_" + stem[:80] + ".png"


def _criterion_label(criterion):
    return {"aicc": "AICc", "aic": "AIC", "bic": "BIC"}.get(criterion, str(criterion))


def _runner_up(selection, best):
    if selection is None:
        return None
    for r in selection.ranking:
        if r["model"] != best and r["model"] in selection.fits:
            return r["model"]
    return None


def draw_trace(fig, res, index=0, *, name="", selection=None):
    """Data, fit and residuals of trace ``index`` of ``res`` on ``fig``."""
    d = res._data[index]
    shift = res.params.get(f"shift[{index}]", 0.0)
    t_ms = (d.t - shift) * 1e3
    fitted = res.predict(index)
    resid = d.force - fitted
    ax, axr = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [2.2, 1.0]})
    ax.plot(t_ms, d.force, ".", ms=3.5, color="#555555", label="data")
    tt = np.linspace(d.t[0], d.t[-1], max(400, 4 * d.t.size))
    ax.plot((tt - shift) * 1e3, res.predict(index, tt), "-", color="#1f5fa8", lw=1.6,
            label=f"{res.family} (fit)")
    if res.diagnostics.get("ringing", {}).get("fitted"):
        ax.plot((tt - shift) * 1e3, res.predict(index, tt, ringing=False), "-",
                color="#7fb3e6", lw=1.0, label=f"{res.family} without the fitted ringing")
    other = _runner_up(selection, res.family)
    if other is not None:
        ro = selection.fits[other]
        ax.plot((tt - shift) * 1e3, ro.predict(index, tt), "--", color="#c0392b",
                lw=1.1, label=f"{other} (next)")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_ylabel("force F [N]")
    title = f"{name or d.label}: {res.family}, reduced chi2 = {res.redchi:.4g}"
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=8, loc="upper right")
    ax.grid(alpha=0.3)
    sd = float(d.sigma)
    axr.axhspan(-2 * sd, 2 * sd, color="#1f5fa8", alpha=0.12, lw=0,
                label=f"+/- 2 noise sd ({sd:.3g} N)")
    axr.plot(t_ms, resid, ".-", ms=3, lw=0.6, color="#333333", label="data - fit")
    axr.axhline(0.0, color="k", lw=0.5)
    rho1 = res.diagnostics.get("rho1", math.nan)
    axr.set_ylabel("residual [N]")
    axr.set_xlabel("time from the fitted contact start t [ms]")
    axr.legend(fontsize=7, loc="upper right",
               title=f"lag-1 autocorrelation {rho1:.3g}", title_fontsize=7)
    axr.grid(alpha=0.3)
    return fig


def draw_ranking(fig, selection):
    """Akaike weights and distances to the best by the criterion, one bar each."""
    rows = list(selection.ranking)
    crit = _criterion_label(selection.criterion)
    names = [r["model"] for r in rows][::-1]
    w = [r["weight"] for r in rows][::-1]
    dl = [r["delta"] for r in rows][::-1]
    axw, axd = fig.subplots(1, 2, sharey=True)
    y = np.arange(len(names))
    colors = ["#1f5fa8" if n == selection.best else "#9aa9bd" for n in names]
    axw.barh(y, w, color=colors)
    axw.set_yticks(y, names, fontsize=8)
    axw.set_xlim(0, 1.05)
    axw.set_xlabel("Akaike weight [-]")
    for yi, wi in zip(y, w):
        axw.text(min(wi + 0.02, 0.8), yi, f"{wi:.3g}", va="center", fontsize=7)
    dpos = [max(x, 0.1) if math.isfinite(x) else np.nan for x in dl]
    axd.barh(y, dpos, color=colors)
    axd.set_xscale("log")
    axd.axvline(2.0, color="#c0392b", lw=0.8, ls="--", label=f"delta {crit} = 2")
    axd.set_xlabel(f"delta {crit} to the best [-] (0 shown at 0.1)")
    axd.legend(fontsize=7, loc="lower right")
    for ax in (axw, axd):
        ax.grid(alpha=0.3, axis="x")
    fig.suptitle(f"Model ranking by {crit}; named: {selection.best}", fontsize=10)
    return fig


def figure_names(names):
    """Distinct PNG names of the traces (an index first when two would clash)."""
    out, used = [], set()
    for i, n in enumerate(names):
        f = trace_figure_name(n)
        if f in used:
            f = trace_figure_name(n, i)
        used.add(f)
        out.append(f)
    return out


def save_figures(res, folder, po, *, names, selection=None, option="--plot", dpi=DPI):
    """Draw every figure of ``res`` into ``folder`` through the PendingOutputs ``po``;
    the file names, ranking last (with a selection)."""
    from matplotlib.figure import Figure
    files = []
    for i, fname in enumerate(figure_names(names)):
        fig = Figure(figsize=FIGSIZE, layout="constrained")
        draw_trace(fig, res, i, name=os.path.basename(str(names[i])), selection=selection)
        fig.savefig(po.path(Path(folder) / fname, option), format="png", dpi=dpi)
        files.append(fname)
    if selection is not None:
        fig = Figure(figsize=RANKING_SIZE, layout="constrained")
        draw_ranking(fig, selection)
        fig.savefig(po.path(Path(folder) / "ranking.png", option), format="png", dpi=dpi)
        files.append("ranking.png")
    return files


def make_folder(out_dir, option, *subfolders):
    """``out_dir`` (and its ``subfolders``) created; a ValueError naming ``option``
    if that fails.  Returns the Path."""
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
        for sub in subfolders:
            (out / sub).mkdir(exist_ok=True)
    except OSError as exc:
        raise ValueError(f"{option}: cannot create the folder {os.fspath(out_dir)!r}: "
                         f"{exc.strerror or exc}") from None
    return out


def plot_fits(res, out_dir, *, names, selection=None, option="--plot", dpi=DPI):
    """Write the figure of each trace of ``res`` (``names``: its files) and, for a
    selection, ``ranking.png`` into ``out_dir`` (created).

    Returns
    -------
    list of Path

    Raises
    ------
    ValueError
        The folder cannot be created or written (naming ``option``).
    """
    out = make_folder(out_dir, option)
    with PendingOutputs() as po:
        files = save_figures(res, out, po, names=names, selection=selection, option=option,
                             dpi=dpi)
    return [out / f for f in files]
