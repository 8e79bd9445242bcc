r"""The contact grid, its evaluation and the uncertainty propagation of
:func:`viscoimpact.lab.analysis.analyze_trace` (its module notes,
"Uncertainties", describe the method).

* :func:`contact_grid`: edge, the samples inside the contact, edge;
* :func:`evaluate`: the kinematics :math:`\ddot x = g - F/m` integrated on the
  grid and every scalar of :func:`~viscoimpact.lab.metrics.contact_metrics`;
* :func:`propagate`: the standard uncertainty of every scalar from the noise
  (Monte Carlo, edges located again), the edges' sampling resolution, the
  impact velocity and the integration (the sampling phase of the contact,
  :func:`_phase_runs`, and the two routes of the works).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.signal import lfilter, savgol_filter

from ..constants import STANDARD_GRAVITY
from .contact import edges
from .metrics import contact_metrics, cumulative_integral

__all__ = ["contact_grid", "evaluate", "propagate"]

#: Quantities of :func:`~viscoimpact.lab.metrics.contact_metrics` that are not
#: uncertain numbers (flags, settings).
_NOT_UNCERTAIN = ("rebound", "x_m_found", "hic_window", "hic_t1", "hic_t2")


def _kinematics(tg, Fg, m, v0, g):
    """Acceleration, velocity and displacement on the contact grid: :math:`\\ddot x
    = g - F/m` from :math:`\\dot x(0) = v_0`, :math:`x(0) = 0`."""
    ag = g - Fg / m
    vg = v0 + cumulative_integral(tg, ag)
    xg = cumulative_integral(tg, vg)
    return ag, vg, xg


def evaluate(tg, Fg, m, v0, g, cfg, warnings=None, with_hic=False):
    """Every scalar of one contact history (grid ``tg`` from the contact start)."""
    ag, vg, xg = _kinematics(tg, Fg, m, v0, g)
    vals = contact_metrics(tg, Fg, vg, xg, m=m, v0=v0, g=g, warnings=warnings,
                           with_hic=with_hic, **cfg)
    return vals, (ag, vg, xg)


def _noise_model(F_all, nb):
    """Lag-1 autocorrelation of the baseline residuals (clipped to [0, 0.98]);
    0 when it is within two of its standard errors (1/sqrt(nb)) of 0.

    A white noise's estimate scatters by 1/sqrt(nb) around 0 (0.12 for a 75-sample
    baseline); clipped at 0 but not tested, its positive half made the Monte Carlo
    noise correlated, which overstated the sigma of the integrated quantities (the
    displacement at separation by 21 %, tests/lab/test_uncertainty_calibration.py).
    A filtered or otherwise correlated noise (rho of 0.5 and more) is far above
    the level."""
    r = F_all[:nb] - np.mean(F_all[:nb])
    den = float(np.dot(r, r))
    if nb < 3 or den <= 0:
        return 0.0
    rho = float(np.dot(r[1:], r[:-1])) / den
    if rho < 2.0 / math.sqrt(nb):
        return 0.0
    return min(rho, 0.98)


def _ar1(rng, shape, rho):
    """Stationary AR(1) noise of unit variance, along the last axis."""
    w = rng.standard_normal(shape)
    if rho == 0.0:
        return w
    out = np.empty(shape)
    out[..., 0] = w[..., 0]
    out[..., 1:] = lfilter([math.sqrt(1.0 - rho * rho)], [1.0, -rho], w[..., 1:], axis=-1,
                           zi=rho * w[..., :1])[0]
    return out


def _scalars(vals):
    return {k: float(v) for k, v in vals.items()
            if k not in _NOT_UNCERTAIN and not k.startswith("_")}


def contact_grid(tr, F, start, end, inside=None):
    """The contact grid of the edges ``start``, ``end``: (times from the start,
    forces, the indices of the samples inside: not within 0.1 dt of an edge,
    unless given)."""
    if inside is None:
        dt = float(np.median(np.diff(tr)))
        inside = np.nonzero((tr > start.t + 0.1 * dt) & (tr < end.t - 0.1 * dt))[0]
    tg = np.concatenate([[start.t], tr[inside], [end.t]]) - start.t
    Fg = np.concatenate([[start.F], F[inside], [end.F]])
    return tg, Fg, inside


def _mc_inside(tr, fixed, st, en, dt):
    """The samples inside a Monte Carlo realisation's edges ``st``, ``en``: those
    of the nominal grid (``fixed``) while they stay inside, others by the rule
    of :func:`contact_grid` (not within 0.1 dt of an edge).

    Whether the sample next to an edge is used depends on where the samples
    fall, and so does the quadrature of the partial edge interval: that is the
    sampling-phase term (:func:`_phase_runs`).  A realisation whose edge moved
    across the 0.1 dt line would otherwise swap that sample in or out and add
    the jump of the quadrature to the noise part as well (the energy residual
    of a Maxwell impact: its noise part 2.0 times its scatter at a fixed
    phase)."""
    keep = np.zeros(tr.size, bool)
    keep[fixed] = True
    ok = np.where(keep, (tr > st.t) & (tr < en.t),
                  (tr > st.t + 0.1 * dt) & (tr < en.t - 0.1 * dt))
    return np.nonzero(ok)[0]


#: Sampling phases of the phase term (uniform over one sampling interval).
PHASES = 16


def _phase_runs(tr, F_all, start, end, fixed, dt, on_grid):
    r"""The scalars of the contact sampled at ``PHASES`` other phases (a list
    of dicts; None for fewer than 7 samples inside).

    Where the samples fall inside the contact (the impact's position inside
    its sampling interval) is uniform over impacts.  It moves the lengths of
    the partial edge intervals, integrated as straight lines -- the work
    :math:`\int F v\,dt` over such an interval, a cubic, is not exact for the
    linear edge model: its error is about :math:`S^2 h^4/(8m)` at a force rate
    :math:`S`, with :math:`h` anywhere in :math:`(0.1, 1.1]\,\Delta t` -- and the
    places of the samples on the curve.  The force is modelled by the samples
    inside (``fixed``), smoothed by a cubic Savitzky--Golay filter of 7 (the
    noise is the Monte Carlo's), a cubic spline through them and the straight
    edge lines, and sampled again with the samples shifted by :math:`(k +
    1/2)\Delta t/K`, ``K = PHASES``, and the grid rule of :func:`contact_grid`
    (``on_grid(tg, Fg, n_interior)`` evaluates a grid).  A ramp or smooth edge
    is the zero of the force, so it stays; a step edge is placed in the middle
    of its sampling interval whatever the phase, so it moves with the samples
    (along its line)."""
    if fixed.size < 7:
        return None
    # the samples on a uniform grid of their mean interval (the record's own
    # times may carry the rounding of a large clock origin: 2.4 % of dt for a
    # LabVIEW time stamp at 50 kHz, which a derivative's maximum would see)
    t0, nint = tr[fixed[0]], int(fixed[-1] - fixed[0])
    dt = (tr[fixed[-1]] - t0) / nint
    ti, Fi = t0 + dt * (fixed - fixed[0]), F_all[fixed]
    Fs = savgol_filter(Fi, 7, 3, mode="interp")
    spline = CubicSpline(ti, Fs)

    def force(tq):
        out = spline(np.clip(tq, ti[0], ti[-1]))
        a = tq < ti[0]
        out[a] = start.F + (Fs[0] - start.F) * (tq[a] - start.t) / (ti[0] - start.t)
        b = tq > ti[-1]
        out[b] = end.F + (Fs[-1] - end.F) * (end.t - tq[b]) / (end.t - ti[-1])
        return out

    base = t0 + dt * np.arange(-2, nint + 3)
    runs = []
    for k in range(PHASES):
        delta = (k + 0.5) / PHASES * dt
        tq = base + delta
        # a step edge keeps its place in the middle of its interval
        eps = delta if delta <= 0.5 * dt else delta - dt
        st, en = [e._replace(t=e.t + eps, F=e.F + e.slope * eps) if e.kind == "step" else e
                  for e in (start, end)]
        tin = tq[(tq > st.t + 0.1 * dt) & (tq < en.t - 0.1 * dt)]
        if tin.size < 5:
            return None
        tg = np.concatenate([[st.t], tin, [en.t]]) - st.t
        Fg = np.concatenate([[st.F], force(tin), [en.F]])
        runs.append(on_grid(tg, Fg, int(tin.size)))
    return runs


def _resolution(edge, dt):
    """The part of an edge's standard uncertainty that is not noise: where
    inside its sampling interval a step or a smooth edge lies (dt/sqrt(12)),
    a tenth of that for a ramp (the floor of :func:`~viscoimpact.lab.contact.rising_edge`)."""
    return dt / math.sqrt(12.0) * (0.1 if edge.kind == "ramp" else 1.0)


def propagate(tr, F_all, start, end, d, threshold, nominal, m, v0, g, v0_sd, cfg,
              mc_samples, mc_seed, min_contact):
    """``(uncertainty, budget, v0_sensitivity)`` of every scalar of ``nominal``.

    ``tr``: record times from its first sample [s]; ``F_all``: the signal as a
    force less its baseline [N]; ``start``, ``end``: the contact's
    :class:`~viscoimpact.lab.contact.Edge`; ``d``: its
    :class:`~viscoimpact.lab.contact.Detection`; ``threshold``: the detection
    level [noise sd]; ``nominal``: :func:`evaluate`'s scalars; ``m`` [kg],
    ``v0`` [m/s], ``g`` [m/s^2], ``v0_sd`` [m/s]; ``cfg``: the keywords of
    :func:`~viscoimpact.lab.metrics.contact_metrics`; ``mc_samples``,
    ``mc_seed``: the Monte Carlo; ``min_contact``: fewest samples of a contact
    (a realisation with fewer counts as failed).  Method: the module notes of
    :mod:`viscoimpact.lab.analysis`.
    """
    keys = list(_scalars(nominal))
    dt = float(np.median(np.diff(tr)))

    fixed = contact_grid(tr, F_all, start, end)[2]

    def at(st, en, v0_=v0, F=F_all, inside=fixed):
        # the perturbed edges of the sensitivities keep the nominal samples
        tg, Fg, inside = contact_grid(tr, F, st, en, inside)
        if inside.size < min_contact:
            return {k: math.nan for k in keys}
        c = dict(cfg, n_interior=int(inside.size))
        with np.errstate(all="ignore"):
            return _scalars(evaluate(tg, Fg, m, v0_, g, c)[0])

    def on_grid(tg, Fg, n_int):
        c = dict(cfg, n_interior=n_int)
        with np.errstate(all="ignore"):
            return _scalars(evaluate(tg, Fg, m, v0, g, c)[0])

    def diff(lo, hi, h):
        return {k: (hi[k] - lo[k]) / (2.0 * h) for k in keys}

    budget = {}
    # noise: Monte Carlo of the record around the contact, edges found again
    noise = {k: 0.0 for k in keys}
    s = d.s
    rho = 0.0
    if s > 0:
        rho = _noise_model(F_all, d.n_base)
        rng = np.random.default_rng(mc_seed)
        w0 = max(d.j_off - 3, 0)
        w1 = min(d.k_off + 4, tr.size)
        sub = tr[w0:w1]
        dd = replace(d, i_pk=d.i_pk - w0, j_off=d.j_off - w0, k_off=d.k_off - w0)
        e = s * _ar1(rng, (mc_samples, w1 - w0), rho)
        e += (s * math.sqrt((1 + rho) / ((1 - rho) * d.n_base))
              * rng.standard_normal((mc_samples, 1)))
        runs = {k: np.full(mc_samples, math.nan) for k in keys}
        for i in range(mc_samples):
            Fp = F_all[w0:w1] + e[i]
            Fr = np.concatenate([F_all[:w0], Fp, F_all[w1:]])
            try:
                st, en = edges(sub, Fp, dd, threshold)
            except (ValueError, FloatingPointError, np.linalg.LinAlgError):
                continue
            r = at(st, en, F=Fr, inside=_mc_inside(tr, fixed, st, en, dt))
            for k in keys:
                runs[k][i] = r[k]
            if "energy_residual" in keys:
                # the energy residual checks the integration: an edge moved
                # against the samples changes it only through the quadrature
                # of the partial interval, as a change of the sampling phase
                # does (which the phase term holds, and over impacts the noise's
                # move of the edges is one); its noise part is the samples' at
                # the nominal edges
                runs["energy_residual"][i] = at(start, end, F=Fr)["energy_residual"]
        for k in keys:
            x = runs[k][np.isfinite(runs[k])]
            noise[k] = float(np.std(x, ddof=1)) if x.size >= 0.8 * mc_samples else math.nan
    budget["noise"] = noise
    # the edges' sampling resolution: derivative times that standard uncertainty
    for name, edge in (("start_edge", start), ("end_edge", end)):
        sd = _resolution(edge, dt)
        h = min(sd, 0.05 * dt)
        dF = edge.slope * h if edge.kind == "step" else 0.0
        lo = edge._replace(t=edge.t - h, F=edge.F - dF)
        hi = edge._replace(t=edge.t + h, F=edge.F + dF)
        if name == "start_edge":
            dq = diff(at(lo, end), at(hi, end), h)
        else:
            dq = diff(at(start, lo), at(start, hi), h)
        budget[name] = {k: abs(v) * sd for k, v in dq.items()}
        if "energy_residual" in budget[name]:
            # the energy residual checks the integration of the history: a real
            # shift of an edge moves the samples with it and leaves the residual
            # unchanged; a shift of the edge alone, samples held, changes only
            # the quadrature of the partial interval, which is the phase term's
            # (for a force step, 3.7 times the scatter observed over the
            # impact's phase in tests/lab/test_uncertainty_calibration.py)
            budget[name]["energy_residual"] = 0.0
    # the impact velocity
    hv = v0_sd if v0_sd > 0 else 1e-4 * v0
    sens = diff(at(start, end, v0 - hv), at(start, end, v0 + hv), hv)
    budget["v0"] = {k: abs(v) * v0_sd for k, v in sens.items()}
    # HIC: linearised noise part, sigma_H = 2.5 H sigma_I / I
    H, t1, t2 = nominal["hic"], nominal["hic_t1"], nominal["hic_t2"]
    budget["noise"]["hic"] = 0.0
    if H > 0 and s > 0:
        T = t2 - t1
        I = (H * T ** 1.5) ** 0.4
        sa = s / (m * STANDARD_GRAVITY)
        nw = T / dt + 1.0
        lr = (1 + rho) / (1 - rho)
        sI = sa * math.sqrt(lr * (nw * dt * dt + T * T / d.n_base))
        budget["noise"]["hic"] = 2.5 * H * sI / I
    for part in ("start_edge", "end_edge", "v0"):
        budget[part]["hic"] = 0.0
    sens["hic"] = 0.0
    # the integration: where the samples fall (the spread over the sampling
    # phase, _phase_runs) and for the works their difference from the energy
    # balance (two routes of integration)
    phase = {k: 0.0 for k in keys}
    runs = _phase_runs(tr, F_all, start, end, fixed, dt, on_grid)
    if runs is not None:
        # a force step is placed in the middle of its sampling interval: where
        # the samples fall is then where the edge lies against the force, which
        # its resolution term holds for every quantity but the energy residual
        step = "step" in (start.kind, end.kind)
        for k in keys:
            if step and k != "energy_residual":
                continue
            x = np.array([r[k] for r in runs])
            x = x[np.isfinite(x)]
            phase[k] = float(np.std(x)) if x.size >= 0.8 * PHASES else math.nan
    phase["hic"] = 0.0
    budget["integration"] = {k: math.hypot(nominal["_integration"].get(k, 0.0), phase[k])
                             for k in keys}
    unc = {}
    for k in keys:
        if not math.isfinite(nominal[k]):
            unc[k] = math.nan
            continue
        unc[k] = math.sqrt(sum(budget[p][k] ** 2 for p in budget))
    return unc, budget, sens
