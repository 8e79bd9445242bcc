r"""The impact of a rigid mass on a linear viscoelastic layer.

:func:`impact` is the main entry point.  For Kelvin--Voigt and Maxwell
without gravity the characteristics come from the closed forms of
:mod:`viscoimpact.formulas.kelvin_voigt` and :mod:`viscoimpact.formulas.maxwell`;
every other case (the standard solid, Prony series, gravity, the overlap
convention) from the exact exponential-sum solution of
:mod:`viscoimpact.solvers.linear` with the event search of
:mod:`viscoimpact.solvers.events` (and :mod:`viscoimpact.solvers.touch`).  The tests
hold both paths against each other and against a high-accuracy numerical integration.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .formulas import kelvin_voigt, maxwell
from ._validate import RATE_RANGE, as_param  # noqa: F401  (RATE_RANGE re-exported)
from ._validate import (check_finite_result, check_time_scales as _check_time_scales, derived,
                        time_scales_in_bounds, time_scales_ok)
from .solvers.closed import fused_into, kelvin_voigt_scalar, maxwell_scalar
from .solvers.events import find_events, start_error
from .solvers.touch import kernel_may_miss as may_miss, resolve_touches
from .solvers.linear import _NEGLIGIBLE, flat_cases, linear_solution, needs_numpy
from .solvers._kernel_linear import characteristics_kernel
from . import _accel
from .models.linear import KelvinVoigt, LinearModel, Maxwell, Prony, StandardSolid

__all__ = ["impact", "ImpactResult", "v0_from_drop_height", "STANDARD_GRAVITY",
           "CHARACTERISTICS"]

from .constants import STANDARD_GRAVITY  # noqa: E402  (re-exported)

#: Names of the six characteristic quantities, in report order, with units.
CHARACTERISTICS = {
    "duration": "s",
    "restitution": "-",
    "max_displacement": "m",
    "time_of_max_displacement": "s",
    "max_force": "N",
    "time_of_max_force": "s",
}

_BLOCK = 32768


def v0_from_drop_height(h0: ArrayLike, g: ArrayLike = STANDARD_GRAVITY) -> Any:
    r"""Impact velocity :math:`v_0 = \sqrt{2 g h_0}` [m/s] of a free fall from
    height ``h0`` [m] (Section 10 of [1]_)."""
    h0 = as_param(h0, "h0", unit="m")
    g = as_param(g, "g", unit="m/s^2")
    return _free_fall_speed(h0, g)[()]


def _free_fall_speed(h0, g):
    """sqrt(2 g h0) without overflow or underflow of the product (h0 = 1e308
    m overflowed, h0 = 5e-324 m with g = 1e-299 underflowed to v0 = 0)."""
    try:
        np.broadcast_shapes(np.shape(h0), np.shape(g))
    except ValueError:
        raise ValueError(f"h0 and g do not broadcast: shapes {np.shape(h0)}, "
                         f"{np.shape(g)}") from None
    return derived("v0 = sqrt(2 g h0)", "m/s",
                   lambda: np.sqrt(2.0 * g) * np.sqrt(h0), h0=h0, g=g)


from ._display import ImpactDisplay  # noqa: E402  (short repr, HTML table, plot: issue 18)


@dataclass(repr=False)
class ImpactResult(ImpactDisplay):
    r"""Characteristics and histories of one impact or an array of impacts.

    Every characteristic is an array of the broadcast shape of the inputs (a
    numpy scalar for a single case).

    Attributes
    ----------
    duration : ndarray
        Contact duration :math:`t_c` [s]; ``inf`` where the impactor never
        separates.
    restitution : ndarray
        Kinematic coefficient of restitution :math:`e_* = -\dot x(t_c)/v_0`
        [-]; 0 without rebound.
    max_displacement, time_of_max_displacement : ndarray
        :math:`x_m` [m] and :math:`t_m` [s]: the largest penetration during
        contact; :math:`t_m` is ``inf`` where the supremum is the limit
        approached as :math:`t \to \infty` (``x_m`` is ``inf`` for endless creep).
    max_force, time_of_max_force : ndarray
        :math:`F_M` [N] and :math:`t_M` [s]; :math:`t_M = 0` where the force is
        largest at the first instant (Kelvin--Voigt with :math:`\eta \ge 1/2`).
    rebound : ndarray of bool
        Whether the impactor separates (``duration`` finite).
    separation : str
        ``"force"`` (contact ends when the force returns to zero) or
        ``"overlap"`` (when the penetration does).
    """

    model: LinearModel
    m: np.ndarray
    v0: np.ndarray
    g: np.ndarray
    separation: str
    duration: np.ndarray
    restitution: np.ndarray
    max_displacement: np.ndarray
    time_of_max_displacement: np.ndarray
    max_force: np.ndarray
    time_of_max_force: np.ndarray
    rebound: np.ndarray
    _solution: object = field(default=None, repr=False)

    @property
    def shape(self):
        return np.shape(self.duration)

    # -- histories ------------------------------------------------------------
    def _sol(self):
        if self._solution is None:
            _, self._solution = _solution(self.model.to_prony(), self.m, self.v0, self.g)
        return self._solution

    def _history(self, t, which):
        t = as_param(t, "t", allow_zero=True, unit="s")
        with np.errstate(over="ignore", invalid="ignore"):
            val = self._history_values(t, which)
        ins = _case_inputs(self.model, self.m, self.v0, self.g)
        ins["t"] = np.max(t)
        check_finite_result({ {"x": "displacement", "v": "velocity", "F": "force"}[which]:
                             (val, False)}, {k: np.reshape(v, np.shape(v) + (1,) * t.ndim)
                                             if k != "t" else v for k, v in ins.items()},
                            what="history")
        return val

    def _history_values(self, t, which):
        sol = self._sol()
        tc = self._flat(self.duration)
        tt = np.broadcast_to(t.reshape(1, -1), (tc.size, t.size))
        if hasattr(sol, "history"):
            # numerically solved models provide their own contact-phase history
            val = sol.history(tt, which)
        elif which == "x":
            val = sol.x(tt)
        elif which == "v":
            val = sol.x.derivative()(tt)
        else:
            val = sol.force()(tt)
        inside = tt <= tc[:, None]
        if not inside.all():
            # after separation: the free flight of the impactor
            fin, xc, vc = self._separation_state()
            dt = tt - np.where(fin, tc, 0.0)[:, None]
            g = self._flat(self.g)[:, None]
            if which == "x":
                free = xc[:, None] + vc[:, None] * dt + 0.5 * g * dt * dt
            elif which == "v":
                free = vc[:, None] + g * dt
            else:
                free = np.zeros_like(dt)
            val = np.where(inside, val, free)
        return val.reshape(self.shape + t.shape)

    def displacement(self, t):
        """Impactor penetration :math:`x(t)` [m] at times ``t`` [s].

        During contact the exact solution; after separation the free flight of
        the impactor (no later contact is followed, see :func:`drop_test`).
        Shape ``result.shape + numpy.shape(t)``.
        """
        return self._history(t, "x")

    def velocity(self, t):
        r"""Impactor velocity :math:`\dot x(t)` [m/s] (positive into the layer)."""
        return self._history(t, "v")

    def force(self, t):
        """Contact force :math:`F(t)` [N]; zero after separation."""
        return self._history(t, "F")

    # -- restitution variants and energy ---------------------------------------
    def _flat(self, a):
        """``a`` broadcast to the shape of the result, flattened (N,)."""
        return np.broadcast_to(np.asarray(a, float), self.shape).reshape(-1)

    def _separation_state(self):
        """Penetration and velocity at separation, flattened (N,)."""
        tc = self._flat(self.duration)
        fin = np.isfinite(tc)
        tcf = np.where(fin, tc, 0.0)
        sol = self._sol()
        # (g = 1.8e308: out of range, inf/nan here, named by the caller's check)
        with np.errstate(over="ignore", invalid="ignore"):
            if hasattr(sol, "history"):
                xc = sol.history(tcf[:, None], "x")[:, 0]
                vc = sol.history(tcf[:, None], "v")[:, 0]
            else:
                xc, vc = sol.x(tcf), sol.x.derivative()(tcf)
        return fin, xc, vc

    def _restitution_with_gravity(self, formula):
        """A restitution variant: ``formula(xc, vc, g)`` (flat arrays of the
        state at separation and of gravity) where the impactor rebounds, 0
        where it does not; :attr:`restitution` itself without gravity."""
        g = self._flat(self.g)
        if not np.any(g):
            return self.restitution
        fin, xc, vc = self._separation_state()
        with np.errstate(invalid="ignore", over="ignore"):
            e = np.where(fin, formula(xc, vc, g), 0.0)
        check_finite_result({"restitution": (e.reshape(self.shape), False)},
                            _case_inputs(self.model, self.m, self.v0, self.g), what="impact")
        return e.reshape(self.shape)[()]

    @property
    def restitution_impulse(self):
        r"""Impulse-based (Poisson) restitution: restitution impulse over
        compression impulse of the contact force,

        .. math:: e_I = \frac{\int_{t_m}^{t_c} F\,dt}{\int_0^{t_m} F\,dt}
                      = \frac{|\dot x(t_c)| + g(t_c - t_m)}{v_0 + g\,t_m},

        compression ending at the time of maximum penetration :math:`t_m`.
        Equal to :attr:`restitution` without gravity; 0 without rebound.
        """
        def e_impulse(xc, vc, g):
            tc, tm = self._flat(self.duration), self._flat(self.time_of_max_displacement)
            v0 = self._flat(self.v0)
            return (-vc + g * (tc - tm)) / (v0 + g * tm)
        return self._restitution_with_gravity(e_impulse)

    @property
    def restitution_energy(self):
        r"""Energetic (Stronge) restitution: square root of the work released by
        the contact force during restitution over the work absorbed during
        compression,

        .. math:: e_E = \sqrt{\frac{\tfrac12\dot x(t_c)^2 + g(x_m - x(t_c))}
                                    {\tfrac12 v_0^2 + g\,x_m}} .

        Equal to :attr:`restitution` without gravity; 0 without rebound.
        """
        def e_energy(xc, vc, g):
            xm, v0 = self._flat(self.max_displacement), self._flat(self.v0)
            return np.sqrt(np.maximum(0.5 * vc ** 2 + g * (xm - xc), 0.0)
                           / (0.5 * v0 ** 2 + g * xm))
        return self._restitution_with_gravity(e_energy)

    @property
    def energy(self):
        """:class:`~viscoimpact.energy.EnergyBalance` of the contact: kinetic,
        gravity, stored and dissipated energy, each computed on its own [J]."""
        if getattr(self, "_energy", None) is None:
            sol = self._sol()
            tc = self._flat(self.duration)
            # an energy beyond the double range becomes inf or NaN here and is
            # reported below as a ValueError naming the inputs
            with np.errstate(over="ignore", invalid="ignore"):
                if hasattr(sol, "energy_balance"):
                    eb = sol.energy_balance(tc)
                else:
                    from .energy import energy_balance
                    eb = energy_balance(sol, tc)
            from .energy import EnergyBalance
            energy = EnergyBalance(*(np.asarray(getattr(eb, f)).reshape(self.shape)[()]
                                     for f in EnergyBalance.__dataclass_fields__))
            creep = ~np.asarray(self.rebound) & (np.asarray(self.max_displacement) == np.inf)
            under = np.broadcast_to(np.asarray(energy.energy_in) == 0, self.shape)
            if under.any():      # v0 = 1e-308: 0.5 m v0^2 underflows, the terms are 0/0
                energy = EnergyBalance(*(np.where(under, np.nan, getattr(energy, f))
                                         for f in EnergyBalance.__dataclass_fields__))
            check_finite_result(
                {f: (np.broadcast_to(getattr(energy, f), self.shape),
                     np.broadcast_to(creep if f in ("gravity_work", "dissipated") else False,
                                     self.shape))
                 for f in EnergyBalance.__dataclass_fields__},
                _case_inputs(self.model, self.m, self.v0, self.g), what="energy")
            self._energy = energy
        return self._energy

    # -- reporting ---------------------------------------------------------------
    def to_dict(self):
        """The six characteristics and ``rebound`` as plain Python values
        (lists for arrays)."""
        out = {}
        for name in CHARACTERISTICS:
            v = np.asarray(getattr(self, name))
            out[name] = float(v) if v.ndim == 0 else v.tolist()
        r = np.asarray(self.rebound)
        out["rebound"] = bool(r) if r.ndim == 0 else r.tolist()
        return out

    def to_pandas(self):
        """The characteristics as a :class:`pandas.DataFrame`, one row per case
        (requires pandas)."""
        import pandas as pd
        data = {name: np.ravel(getattr(self, name)) for name in CHARACTERISTICS}
        data["rebound"] = np.ravel(self.rebound)
        return pd.DataFrame(data)

    def __str__(self):
        if self.shape != ():
            return f"ImpactResult(shape={self.shape}, separation={self.separation!r})"
        rows = [f"{name:<26s} {float(getattr(self, name)):.6g} {unit}"
                for name, unit in CHARACTERISTICS.items()]
        rows.append(f"{'rebound':<26s} {bool(self.rebound)}")
        return "\n".join(rows)


def _validate_inputs(model, m, v0, h0, g, separation):
    if not (isinstance(model, LinearModel) or hasattr(model, "solve_impact")):
        raise ValueError(f"model must be a viscoimpact model (KelvinVoigt, Maxwell, "
                         f"StandardSolid, Prony, or a non-linear/relaxation model), "
                         f"got {type(model).__name__}")
    m = as_param(m, "m", unit="kg")
    if g is None:       # a drop height implies standard gravity, a velocity none
        g = STANDARD_GRAVITY if h0 is not None else 0.0
    g = as_param(g, "g", allow_zero=True, unit="m/s^2")
    if (v0 is None) == (h0 is None):
        raise ValueError("give exactly one of v0 (impact velocity) and h0 (drop height)")
    if v0 is not None:
        v0 = as_param(v0, "v0", unit="m/s")
    else:
        h0 = as_param(h0, "h0", unit="m")
        if np.any(g <= 0):
            raise ValueError("h0 needs g > 0 m/s^2 to give an impact velocity "
                             f"(v0 = sqrt(2 g h0)), got g={float(np.min(g))!r}")
        v0 = _free_fall_speed(h0, g)
    if not isinstance(separation, str) or separation not in ("force", "overlap"):
        raise ValueError(f"separation must be 'force' or 'overlap', got {separation!r}")
    try:
        t = type(model)
        ms = model.k.shape if (t is KelvinVoigt or t is Maxwell) and \
            model.k.shape == model.b.shape else model.shape
        shape = ms if m.shape == v0.shape == g.shape == () else \
            np.broadcast_shapes(ms, m.shape, v0.shape, g.shape)
    except ValueError:
        raise ValueError(f"model parameters (shape {model.shape}), m {m.shape}, v0 "
                         f"{v0.shape} and g {g.shape} do not broadcast together") from None
    if isinstance(model, LinearModel) and not _time_scales_in_bounds(model, m, g):
        _check_time_scales(model, m, g)
    return m, v0, g, shape


def _time_scales_in_bounds(model, m, g):
    """:func:`~viscoimpact._validate.time_scales_bounded` of the model's
    cases: True proves that :func:`~viscoimpact._validate.check_time_scales`
    passes."""
    return time_scales_in_bounds(model, m, g, (KelvinVoigt, Maxwell, StandardSolid, Prony))


# --- the scalar call: one case of plain numbers (issue 17) ----------------
_F64 = np.float64
_INF = math.inf
_TRUE, _FALSE = np.True_, np.False_


def _plain(x):
    """``x`` as a float if it is a plain ``float``, ``int`` (not ``bool``) or
    ``numpy.float64`` within the double range, else None."""
    t = type(x)
    if t is float or t is _F64:
        return x
    if t is int:
        try:
            return float(x)
        except OverflowError:
            return None
    return None


def _scalar_prony(model):
    """The Prony form ``(kinf, b, k, tau)`` of a scalar linear model as plain
    floats, computed as ``model.to_prony()`` does; None for anything else
    (arrays, subclasses, non-linear models)."""
    t = type(model)
    try:
        if t is KelvinVoigt or t is Maxwell:
            k, b = model.k, model.b
            if type(k) is not np.ndarray or type(b) is not np.ndarray or k.ndim or b.ndim:
                return None
            k, b = float(k), float(b)
            if t is KelvinVoigt:
                return k, b, (), ()
            return 0.0 * k, 0.0, (k,), (b / k,)
        if t is StandardSolid:
            k0, kinf, tau = model.k0, model.kinf, model.tau
            if type(k0) is not np.ndarray or type(kinf) is not np.ndarray \
                    or type(tau) is not np.ndarray or k0.ndim or kinf.ndim or tau.ndim:
                return None
            k0, kinf = float(k0), float(kinf)
            return kinf, 0.0, (k0 - kinf,), (float(tau),)
        if t is Prony:
            kinf, b, k, tau = model.kinf, model.b, model.k, model.tau
            if type(kinf) is not np.ndarray or type(b) is not np.ndarray or kinf.ndim \
                    or b.ndim or type(k) is not np.ndarray or type(tau) is not np.ndarray \
                    or k.ndim != 1 or k.shape != tau.shape:
                return None
            return float(kinf), float(b), tuple(k.tolist()), tuple(tau.tolist())
    except (TypeError, ValueError, ArithmeticError):
        return None
    return None


def _lean_impact(model, m, v0, h0, g, separation):
    """:func:`impact` of one case of plain numbers on a scalar linear model,
    without numpy's per-call cost; None wherever anything is not plain (an
    array, a Quantity, a value out of range, a rate near a bound, a result
    that is not finite...), and :func:`impact` then takes its general route,
    which checks (and names) everything.  The checks made here are those of
    the general route, on the same values: m > 0, v0 > 0 (or h0 > 0 with g >
    0), g >= 0, all finite; the rates of the equations of motion in range
    (``_validate.time_scales_ok``); every characteristic finite where it must
    be.  The values are those of the general route: Kelvin--Voigt and Maxwell
    (force separation, g = 0) by the closed forms of
    :mod:`viscoimpact.solvers.closed` on floats, every other case by the same
    solver on arrays of one case."""
    if type(separation) is not str:
        return None
    m = _plain(m)
    if m is None or not 0.0 < m < _INF:
        return None
    if h0 is None:
        if v0 is None:
            return None
        v0 = _plain(v0)
        if v0 is None or not 0.0 < v0 < _INF:
            return None
        if g is None:
            g = 0.0
        else:
            g = _plain(g)
            if g is None or not 0.0 <= g < _INF:
                return None
    else:
        if v0 is not None:
            return None
        h0 = _plain(h0)
        g = STANDARD_GRAVITY if g is None else _plain(g)
        if h0 is None or g is None or not (0.0 < h0 < _INF and 0.0 < g < _INF):
            return None
        v0 = math.sqrt(2.0 * g) * math.sqrt(h0)       # as _free_fall_speed
        if not 0.0 < v0 < _INF:
            return None
    p = _scalar_prony(model)
    if p is None:
        return None
    kinf, b, k, tau = p
    if not time_scales_ok(kinf, b, k, tau, m, g):
        return None
    t = type(model)
    if g == 0.0 and separation == "force" and (t is KelvinVoigt or t is Maxwell):
        try:
            if t is KelvinVoigt:
                vals = kelvin_voigt_scalar(kinf, b, m, v0)
            else:
                vals = maxwell_scalar(k[0], float(model.b), m, v0)
        except ArithmeticError:
            return None
    elif separation == "force" or separation == "overlap":
        vals = None
    else:
        return None
    M, V, G = np.array(m), np.array(v0), np.array(g)
    if vals is None:            # one case through the general route's solver
        kv0 = t is KelvinVoigt and g == 0.0         # (the overlap closed forms)
        lean = None if kv0 else _lean_compiled(kinf, b, k, tau, m, v0, g, separation)
        if lean is not None:
            vals = lean
        elif kv0:
            ch = _closed_form(model, M, V, separation)
        else:
            n = len(k)
            cases = (np.array([kinf]), np.array([b]), np.array(k, dtype=float).reshape(1, n),
                     np.array(tau, dtype=float).reshape(1, n), np.array([m]),
                     np.array([v0]), np.array([g]))
            ch = _general(model, M, V, G, separation, (), cases=cases)
        if lean is None:
            vals = tuple(float(ch[q]) for q in CHARACTERISTICS)
    tc, e, xm, tm, FM, tM = vals
    # as _check_characteristics: no NaN; inf only for the duration (no
    # rebound), the times of the suprema and the penetration of endless creep
    if not (-_INF < e < _INF and -_INF < FM < _INF and tc == tc and tm == tm and tM == tM
            and (-_INF < xm < _INF or (xm == _INF and tc == _INF and g > 0 and kinf == 0))):
        return None
    return ImpactResult(model, M, V, G, separation, _F64(tc), _F64(e), _F64(xm), _F64(tm),
                        _F64(FM), _F64(tM), _TRUE if tc < _INF else _FALSE)


def _lean_compiled(kinf, b, k, tau, m, v0, g, separation):
    """The six characteristics of one case (floats) by the fused compiled
    kernel, as :func:`_general` computes them there, without its array
    bookkeeping; None where :func:`_general` would do more (no accelerator;
    magnitudes that :func:`_units` rescales, judged with a margin; branches
    that ``merge_branches`` changes; a case the kernel hands back)."""
    n = len(k)
    if n > 1 or not _accel.enabled(1, per_case=0.0, per_call=3e-3):
        return None
    k0 = kinf + sum(k)
    if any(ki <= _NEGLIGIBLE * k0 for ki in k):
        return None
    try:
        lk0, lm = math.log2(k0), math.log2(m)
        lT = 0.5 * (lm - lk0)
        lL = math.log2(v0) + lT
        if g > 0:
            lL = max(lL, math.log2(g) + 2 * lT)
    except (ValueError, ArithmeticError):
        return None
    if not (abs(lk0) < 99.0 and abs(lm) < 99.0 and abs(lT) < 99.0 and abs(lL) < 99.0):
        return None
    res = np.empty((1, 6))
    status = np.zeros(1, dtype=np.int64)
    characteristics_kernel(separation == "force", np.array([kinf]), np.array([b]),
                           np.array([k], dtype=float).reshape(1, n),
                           np.array([tau], dtype=float).reshape(1, n), np.array([m]),
                           np.array([v0]), np.array([g]), res, status)
    if status[0] or may_miss(np.array([kinf]), np.array([k], float).reshape(1, n), m, g, res)[0]:
        return None
    return tuple(res[0].tolist())


def impact(model: Any, m: ArrayLike, v0: ArrayLike | None = None, *, h0: ArrayLike | None = None,
           g: ArrayLike | None = None, separation: str = "force") -> "ImpactResult":
    r"""Impact of a rigid mass on a linear viscoelastic layer.

    Solves :math:`m\ddot x = mg - F` with :math:`x(0) = 0`,
    :math:`\dot x(0) = v_0` and the model's force law, exactly, until the
    contact ends.

    Parameters
    ----------
    model : LinearModel
        :class:`~viscoimpact.KelvinVoigt`, :class:`~viscoimpact.Maxwell`,
        :class:`~viscoimpact.StandardSolid` or :class:`~viscoimpact.Prony`.
    m : array_like
        Impactor mass [kg], ``> 0``.
    v0 : array_like, optional
        Impact velocity [m/s], ``> 0``.
    h0 : array_like, optional
        Drop height [m] instead of ``v0``: :math:`v_0 = \sqrt{2 g h_0}` (needs
        ``g > 0``).
    g : array_like, optional
        Gravity acting on the impactor during contact [m/s^2], ``>= 0``.
        Default: 0 with ``v0`` (a free collision, Sections 2--6 of [1]_) and
        ``viscoimpact.STANDARD_GRAVITY`` with ``h0`` (a drop-weight test,
        Sections 7--8), as in :func:`sweep` and the command line.  Give ``g``
        to override either.
    separation : {"force", "overlap"}
        When contact ends: at the first :math:`t > 0` where the force returns to
        zero (the paper's definition, default), or where the penetration does
        (the half-period convention of DEM codes).

    Returns
    -------
    ImpactResult

    Notes
    -----
    Every parameter of the model, ``m``, ``v0``/``h0`` and ``g`` may be an array;
    they broadcast together, and regimes may mix within one array.  Each may
    also be a pint ``Quantity`` (of arrays, too), converted to SI; plain
    numbers are SI.  A call with plain numbers (``float``, ``int``,
    ``numpy.float64``) on a model of scalar parameters takes a lean route
    (the same checks and values, a few microseconds for Kelvin--Voigt).
    """
    res = _lean_impact(model, m, v0, h0, g, separation)
    if res is not None:
        return res
    m, v0, g, shape = _validate_inputs(model, m, v0, h0, g, separation)
    if not isinstance(model, LinearModel):
        # Protocol for models solved numerically (viscoimpact.nonlinear,
        # viscoimpact.relaxation): ``solve_impact`` receives validated,
        # broadcastable m, v0, g and returns (characteristics, solution) where
        # characteristics maps every name of CHARACTERISTICS to an array of
        # ``shape`` and ``solution.history(t, which)`` evaluates the contact
        # phase ("x", "v" or "F") at times t of shape (N, M), N = prod(shape).
        ch, sol = model.solve_impact(m, v0, g, separation, shape)
        ch = {k: np.asarray(ch[k], dtype=float).reshape(shape)[()] for k in CHARACTERISTICS}
        res = ImpactResult(model=model, m=m, v0=v0, g=g, separation=separation,
                           rebound=np.isfinite(ch["duration"]), _solution=sol, **ch)
        res.info = getattr(sol, "info", None)   # solver diagnostics (error estimates, fits)
        return res
    ch, _ = _linear_characteristics(model, m, v0, g, separation, shape)
    return ImpactResult(model=model, m=m, v0=v0, g=g, separation=separation,
                        rebound=np.isfinite(ch["duration"]), **ch)


def _fused(model, m, v0, g, separation):
    """The kind of fused closed form of :mod:`viscoimpact.solvers.closed` that
    solves these cases (Kelvin--Voigt or Maxwell, no gravity, force
    separation), or None."""
    t = type(model)
    if separation != "force" or (t is not KelvinVoigt and t is not Maxwell) or \
            (float(g) != 0.0 if g.ndim == 0 else np.any(g)):
        return None
    return "kelvin_voigt" if t is KelvinVoigt else "maxwell"


def _linear_characteristics(model, m, v0, g, separation, shape, out=None, rebound=None):
    """The six characteristics (name -> array of ``shape``, numpy scalars for
    ``shape == ()``) of validated inputs on a linear model, checked by
    :func:`_check_characteristics`.  With ``out`` (name -> contiguous 1-D
    float64 arrays of ``prod(shape)``) the fused closed forms write into it
    (and the arrays returned are those of ``out``; the other paths return
    their own arrays), and with ``rebound`` (a bool array of that size) too
    where they can.  Returns ``(characteristics, rebound written)``."""
    kind = _fused(model, m, v0, g, separation)
    written = False
    if kind is not None:
        n = int(np.prod(shape))
        k, b = (a.reshape(-1) if a.shape == shape and a.flags.c_contiguous else
                np.ascontiguousarray(np.broadcast_to(a, shape), dtype=float).reshape(-1)
                for a in (model.k, model.b))
        # m and v0 the same for every case: passed as floats (not broadcast)
        mm, vv = (float(a) if a.ndim == 0 else np.broadcast_to(a, shape).reshape(-1)
                  for a in (m, v0))
        ch = {q: np.empty(n) for q in CHARACTERISTICS} if out is None else out
        checked = fused_into(kind, k, b, mm, vv, ch, rebound)
        written = checked and rebound is not None
        if out is None:
            ch = {q: ch[q].reshape(shape)[()] for q in CHARACTERISTICS}
        if checked:         # the compiled loop checked every value
            return ch, written
    elif type(model) is KelvinVoigt and not np.any(g):
        ch = _closed_form(model, m, v0, separation)
        ch = {q: np.broadcast_to(v, shape).copy()[()] for q, v in ch.items()}
    else:
        ch = _general(model, m, v0, g, separation, shape)
    _check_characteristics(model, ch, m, v0, g)
    return ch, written


def _impact_into(dest, model, m, v0=None, *, h0=None, g=None, separation="force"):
    """:func:`impact` with its characteristics and ``rebound`` written into
    ``dest`` (name -> contiguous 1-D arrays; characteristics float64, ``rebound``
    bool or float64), for :func:`viscoimpact.sweep`: the fused closed forms
    write there directly, without an :class:`ImpactResult` or copies.  The
    same checks as :func:`impact`.  Returns the shape of the result; nothing is
    written if it has not ``len(dest["duration"])`` cases."""
    n = len(dest["duration"])
    if isinstance(model, LinearModel):
        m, v0, g, shape = _validate_inputs(model, m, v0, h0, g, separation)
        if int(np.prod(shape)) != n:
            return shape
        if _fused(model, m, v0, g, separation) is not None:
            rb = dest["rebound"]
            _, written = _linear_characteristics(
                model, m, v0, g, separation, shape, out=dest,
                rebound=rb if rb.dtype == bool and rb.flags.c_contiguous else None)
        else:
            ch, written = _linear_characteristics(model, m, v0, g, separation, shape)
            for q in CHARACTERISTICS:
                np.copyto(dest[q], np.reshape(ch[q], -1))
        if not written:
            np.isfinite(dest["duration"], out=dest["rebound"])
        return shape
    res = impact(model, m, v0, h0=h0, g=g, separation=separation)
    if int(np.prod(res.shape)) == n:
        for q in tuple(CHARACTERISTICS) + ("rebound",):
            v = getattr(res, q)
            np.copyto(dest[q], np.reshape(v, -1) if np.ndim(v) else v)
    return res.shape


def _case_inputs(model, m, v0, g):
    """The inputs of every case (name -> array), quoted by overflow errors."""
    out = dict(m=m, v0=v0, g=g)
    if type(model) in (KelvinVoigt, Maxwell):
        out.update(k=model.k, b=model.b)
    elif all(hasattr(model, a) for a in ("k0", "kinf", "tau")) and \
            isinstance(model, LinearModel) and model.to_prony().n_branches == 1:
        out.update(k0=model.k0, kinf=model.kinf, tau=model.tau)
    elif isinstance(model, LinearModel):
        p = model.to_prony()
        out.update(kinf=p.kinf, b=p.b)
        for i in range(p.n_branches):
            out[f"k[{i}]"] = p.k[..., i]
            out[f"tau[{i}]"] = p.tau[..., i]
    return out


def _finite(a):
    """True proves that the float array ``a`` holds no NaN and no infinity:
    its sum is finite (one reduction; a sum beyond the double range of finite
    entries is a false alarm, without a warning: the entries are then looked at)."""
    with np.errstate(over="ignore", invalid="ignore"):      # (sweep at v0 = 1e308)
        return -_INF < float(np.add.reduce(a, axis=None)) < _INF


def _no_nan(a):
    """True proves that ``a`` holds no NaN: its sum is not NaN (a false alarm
    only for entries of both infinities)."""
    with np.errstate(over="ignore", invalid="ignore"):
        s = float(np.add.reduce(a, axis=None))
    return s == s


def _check_characteristics(model, ch, m, v0, g):
    """No NaN, and inf only where it is a documented limit: the duration of an
    impact without rebound, the times of suprema reached as t -> inf, the
    penetration of endless creep (kinf = 0 under gravity).  Anything else
    means that a result of finite input left the double range: ValueError."""
    if all(_no_nan(ch[q]) for q in ("duration", "time_of_max_displacement",
                                    "time_of_max_force")) \
            and all(_finite(ch[q]) for q in ("restitution", "max_displacement", "max_force")):
        return          # (the common case, by two reductions per quantity)
    shape = np.shape(ch["duration"])
    noreb = ~np.isfinite(np.asarray(ch["duration"], float))
    creep = noreb & (np.asarray(g) > 0)
    if isinstance(model, LinearModel):
        creep = creep & (model.to_prony().kinf == 0)
    ok_inf = dict(duration=noreb, restitution=False, max_displacement=creep,
                  time_of_max_displacement=True, max_force=False, time_of_max_force=True)
    check_finite_result({q: (np.broadcast_to(ch[q], shape), np.broadcast_to(ok_inf[q], shape))
                         for q in CHARACTERISTICS},
                        lambda: _case_inputs(model, m, v0, g), what="impact")


def _closed_form(model, m, v0, separation):
    # a product beyond the double range is inf here; the caller's check makes it
    # the ValueError naming the inputs (no warning first: v0 = 1e308, "overlap")
    with np.errstate(over="ignore"):
        return _closed_form_values(model, m, v0, separation)


def _closed_form_values(model, m, v0, separation):
    w0 = np.sqrt(model.k / m)
    if type(model) is KelvinVoigt:
        eta = model.b / (2.0 * np.sqrt(model.k * m))
        A = kelvin_voigt.damped_arctan_ratio(eta)
        tM = kelvin_voigt.kelvin_voigt_time_of_max_force(eta)
        if separation == "force":
            tc = 2.0 * A / w0                                  # Eq. (1.10)
            e = np.exp(-2.0 * eta * A)                         # Eq. (1.14)
        else:
            tc = kelvin_voigt.kelvin_voigt_overlap_duration(eta) / w0
            e = kelvin_voigt.kelvin_voigt_overlap_restitution(eta)
        return dict(duration=tc, restitution=e,
                    max_displacement=v0 / w0 * np.exp(-eta * A),        # Eq. (1.17)
                    time_of_max_displacement=A / w0,                    # Eq. (1.15)
                    max_force=m * v0 * w0 * kelvin_voigt.kelvin_voigt_max_force(eta),
                    time_of_max_force=tM / w0)
    zeta = np.sqrt(model.k * m) / (2.0 * model.b)
    return dict(duration=maxwell.maxwell_duration(zeta) / w0,
                restitution=maxwell.maxwell_restitution(zeta),
                max_displacement=v0 / w0 * maxwell.maxwell_max_displacement(zeta),
                time_of_max_displacement=maxwell.maxwell_time_of_max_displacement(zeta) / w0,
                max_force=m * v0 * w0 * maxwell.maxwell_max_force(zeta),
                time_of_max_force=maxwell.maxwell_time_of_max_force(zeta) / w0)


def _units(cases):
    """Units of time 2^eT ~ 1/omega0, mass 2^eM ~ m and length 2^eL ~ max(v0 T,
    g T^2) per case, and the cases in these units (exact: powers of two).

    Outside a box of ordinary magnitudes the exact solution is made in these
    units, so that no intermediate history overflows (m = 1e-50 kg, k0 = 1e150
    N/m, v0 = 1e100 m/s gave a restitution 0.2 % off; v0 = 1e308 m/s a
    RuntimeError); inside it (``scaled`` False) the units are 1.  Returns
    ``(scaled, (eT, eM, eL), cases')``.
    """
    kinf, b, k, tau, mm, vv, gg = cases
    with np.errstate(all="ignore"):
        lk0 = np.log2(kinf + k.sum(axis=1))
        lm = np.log2(mm)
        lT = 0.5 * (lm - lk0)
        lL = np.maximum(np.log2(vv) + lT, np.log2(gg) + 2 * lT)
    box = 100.0                                  # |log2| of ordinary magnitudes
    scaled = ~((np.abs(lm) < box) & (np.abs(lk0) < box) & (np.abs(lT) < box)
               & (np.abs(lL) < box))
    eT = np.where(scaled, np.round(lT), 0).astype(int)
    eM = np.where(scaled, np.round(lm), 0).astype(int)
    eL = np.where(scaled & np.isfinite(lL), np.round(lL), 0).astype(int)
    if scaled.any():
        kinf, k = np.ldexp(kinf, 2 * eT - eM), np.ldexp(k, (2 * eT - eM)[:, None])
        b, tau = np.ldexp(b, eT - eM), np.ldexp(tau, -eT[:, None])
        mm, vv, gg = np.ldexp(mm, -eM), np.ldexp(vv, eT - eL), np.ldexp(gg, 2 * eT - eL)
    return scaled, (eT, eM, eL), (kinf, b, k, tau, mm, vv, gg)


class _SolutionInUnits:
    """A linear solution made in the units of :func:`_units`, seen in SI:
    ``x`` and ``force()`` converted exactly, ``energy_balance`` in J."""

    def __init__(self, sol, exps, m, v0, g):
        self._sol = sol
        self._eT, self._eM, self._eL = exps
        self.N = sol.N
        self.m, self.v0, self.g = m, v0, g
        self.x = sol.x.rescaled(self._eT, self._eL)

    def force(self):
        return self._sol.force().rescaled(self._eT, self._eM + self._eL - 2 * self._eT)

    def energy_balance(self, tc):
        from .energy import EnergyBalance, energy_balance
        with np.errstate(over="ignore", under="ignore"):
            tcu = np.ldexp(np.asarray(tc, dtype=float), -self._eT)
            eb = (self._sol.energy_balance(tcu) if hasattr(self._sol, "energy_balance")
                  else energy_balance(self._sol, tcu))
            eE = self._eM + 2 * self._eL - 2 * self._eT
            return EnergyBalance(*(np.ldexp(np.asarray(getattr(eb, f), dtype=float), eE)
                                   for f in EnergyBalance.__dataclass_fields__))


def _solution(prony, m, v0, g):
    """The exact solution of the cases (flattened), in SI; made in the units of
    :func:`_units` where the magnitudes call for it."""
    shape, cases = flat_cases(prony, m, v0, g)
    scaled, exps, units = _units(cases)
    if not scaled.any():
        return shape, linear_solution(*cases)
    return shape, _SolutionInUnits(linear_solution(*units), exps, cases[4], cases[5], cases[6])


def _general(model, m, v0, g, separation, shape, cases=None):
    """The characteristics by the exact solution; ``cases``: the flat cases
    of ``flat_cases`` if already made."""
    N = int(np.prod(shape))
    out = {k: np.empty(N) for k in CHARACTERISTICS}
    # flatten broadcast inputs once; solve in blocks to bound memory
    if cases is None:
        _, cases = flat_cases(model.to_prony(), m, v0, g, shape)
    scaled, (eT, eM, eL), (kinf, b, k, tau, mm, vv, gg) = _units(cases)
    compiled = _accel.enabled(N)
    for s in range(0, N, _BLOCK):
        sl = slice(s, min(N, s + _BLOCK))
        blk = tuple(a[sl] for a in (kinf, b, k, tau, mm, vv, gg))
        todo = _compiled_characteristics(blk, separation, out, sl) if compiled else None
        if todo is None:                    # the numpy path, every case of the block
            sol = linear_solution(*blk)
            res = characteristics_of(sol, separation)
            for key in CHARACTERISTICS:
                out[key][sl] = res[key]
        elif todo.size:                     # the cases the compiled kernel handed back
            sol = linear_solution(*(a[todo] for a in blk))
            res = characteristics_of(sol, separation)
            for key in CHARACTERISTICS:
                out[key][sl][todo] = res[key]
    if scaled.any():
        with np.errstate(over="ignore", under="ignore"):
            for key in ("duration", "time_of_max_displacement", "time_of_max_force"):
                out[key] = np.ldexp(out[key], eT)
            out["max_displacement"] = np.ldexp(out["max_displacement"], eL)
            out["max_force"] = np.ldexp(out["max_force"], eM + eL - 2 * eT)
            # v0 subnormal in units (v0 = 5e-324 under g = 2e7): its lost digits, exactly
            out["restitution"] *= np.where(vv > 0, np.ldexp(vv, eL - eT) / cases[5], 1.0)
    return {k: v.reshape(shape)[()] for k, v in out.items()}


def _compiled_characteristics(blk, separation, out, sl):
    """The six characteristics of the cases ``blk`` (the arguments of
    ``linear_solution``) by the fused compiled kernel of
    :mod:`viscoimpact.solvers._kernel_linear` (the exact solution, its event
    search and the restitution in one loop per case), written into
    ``out[name][sl]``.  Returns the indices (within the block) of the cases it
    handed back, for the numpy path; None if it does not apply to the block
    (``solvers.branches.needs_numpy``: equal or fast relaxation times)."""
    kinf, b, k, tau, mm, vv, gg = blk
    if needs_numpy(kinf, k, tau, mm):
        return None
    n = kinf.size
    res = np.empty((n, 6))
    status = np.zeros(n, dtype=np.int64)
    c = np.ascontiguousarray
    characteristics_kernel(separation == "force", c(kinf, dtype=float), c(b, dtype=float),
                           c(k, dtype=float), c(tau, dtype=float), c(mm, dtype=float),
                           c(vv, dtype=float), c(gg, dtype=float), res, status)
    for j, key in enumerate(CHARACTERISTICS):
        out[key][sl] = res[:, j]
    return np.flatnonzero(status.astype(bool) | may_miss(kinf, k, mm, gg, res))


def characteristics_of(sol, separation="force"):
    """The six characteristics of a :class:`~viscoimpact.solvers.linear.LinearImpactSolution`."""
    x, v = sol.x, sol.x.derivative()
    F = sol.force()
    dF = F.derivative()
    ddF = dF.derivative()
    if separation == "force":
        target, dtarget = F, dF
    else:
        target, dtarget = x, v
    hist = (target, dtarget, x, v, F, dF, ddF)
    err = start_error(x, v, getattr(sol, "x0", np.zeros(sol.N)), sol.v0)
    ev = resolve_touches(sol, find_events(*hist, touch_ok=True, start_error=err), separation, hist)
    tc, e = ev["t_c"], np.zeros(sol.N)
    idx = np.nonzero(np.isfinite(tc))[0]
    with np.errstate(divide="ignore", over="ignore"):   # v0 0 in units: inf, named by the caller
        e[idx] = -v.take(idx)(tc[idx]) / sol.v0[idx] + 0.0  # no negative zero
        e = np.where(np.isnan(ev["v_c"]), e, -ev["v_c"] / sol.v0)   # (solvers.touch)
    return dict(duration=tc, restitution=e, max_displacement=ev["x_m"],
                time_of_max_displacement=ev["t_m"], max_force=ev["F_M"],
                time_of_max_force=ev["t_M"])
