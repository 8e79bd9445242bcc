r"""A drop-weight test followed through repeated bounces.

The impactor falls from height :math:`h_0` onto the layer, hits it, and —
if it rebounds — flies, falls back and hits the layer again, until it comes
to rest or ``max_bounces`` contacts have been followed.

Between contacts the layer is free (:math:`F = 0`) and recovers as its model
says: with a parallel dashpot (:math:`b > 0`, e.g. Kelvin--Voigt)

.. math:: \dot x_s = -(k_\infty x_s + \textstyle\sum_i F_i)/b,\qquad
          \dot F_i = k_i \dot x_s - F_i/\tau_i ;

without one (:math:`b = 0`: Maxwell, standard solid) the constraint
:math:`k_\infty x_s + \sum_i F_i = 0` holds, so that
:math:`\dot x_s = \sum_i (F_i/\tau_i) / (k_\infty + \sum_i k_i)` — a Maxwell
dashpot keeps its set, the standard solid recovers partly.  These linear
systems are solved exactly (matrix exponential).  A new contact starts when
the falling impactor meets the recovering surface; it is solved exactly from
the layer's state at that instant (:class:`~viscoimpact.solvers.linear.LinearImpactSolution`
with an initial state).

Energies: the potential energy is :math:`-m g x` (penetration :math:`x` positive
downwards from the undeformed surface); the layer's elastic energy is
:math:`U = \tfrac12 k_\infty x_s^2 + \sum_i F_i^2/(2k_i)`; the energy
dissipated during a flight is the decrease of :math:`U` (no work is done on a
free layer).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy.linalg import expm
from scipy.optimize import brentq

from ._validate import as_param, check_time_scales, derived
from .energy import energy_balance
from .solvers.events import find_events
from .constants import STANDARD_GRAVITY
from .solvers.linear import LinearImpactSolution, merge_branches
from .models.linear import LinearModel, Prony

__all__ = ["drop_test", "DropTestResult", "Bounce"]


@dataclass
class Bounce:
    """One contact of a drop test and the flight after it (SI units)."""

    start_time: float            #: time of first contact of this bounce [s]
    impact_velocity: float       #: impactor velocity at contact [m/s]
    initial_penetration: float   #: surface position at contact (not recovered set) [m]
    duration: float              #: contact duration [s] (inf: comes to rest)
    restitution: float           #: -(velocity at separation)/impact velocity [-]
    max_force: float             #: peak force [N]
    max_displacement: float      #: peak penetration below the undeformed surface [m]
    flight_time: float           #: time in the air after this contact [s] (nan if none)
    kinetic_in: float            #: kinetic energy at contact [J]
    kinetic_out: float           #: kinetic energy at separation [J]
    gravity_work: float          #: work of gravity during contact [J]
    stored_in: float             #: elastic energy in the layer at contact [J]
    stored_out: float            #: elastic energy in the layer at separation [J]
    dissipated_contact: float    #: dissipated during contact [J]
    dissipated_flight: float     #: dissipated in the recovering layer during the flight [J]

    @property
    def rebound(self):
        return bool(np.isfinite(self.duration))


from ._display import Display  # noqa: E402  (short repr, HTML table: issue 18)


@dataclass(repr=False)
class DropTestResult(Display):
    """The sequence of bounces of a drop test."""

    model: LinearModel
    m: float
    h0: float
    g: float
    bounces: list = field(default_factory=list)
    outcome: str = ""  #: "rest" (the impactor stays on the layer) or "max_bounces"

    @property
    def n_bounces(self):
        return len(self.bounces)

    def table(self):
        """Per-bounce quantities as a dict of numpy arrays."""
        names = Bounce.__dataclass_fields__
        return {n: np.array([getattr(b, n) for b in self.bounces]) for n in names}

    def to_pandas(self):
        import pandas as pd
        return pd.DataFrame(self.table())

    @property
    def total_dissipated(self):
        return float(sum(b.dissipated_contact + (0.0 if np.isnan(b.dissipated_flight)
                                                 else b.dissipated_flight)
                         for b in self.bounces if np.isfinite(b.dissipated_contact)))


def _flight_matrix(kinf, b, k, tau):
    """Matrix M of the free layer z' = M z, z = (x_s, F_1..F_n)."""
    n = len(k)
    M = np.zeros((n + 1, n + 1))
    if b > 0:
        row = -np.r_[kinf, np.ones(n)] / b          # x_s' = -(kinf x_s + sum F)/b
    else:
        row = np.r_[0.0, 1.0 / tau] / (kinf + np.sum(k))
    M[0] = row
    for i in range(n):
        M[1 + i] = k[i] * row
        M[1 + i, 1 + i] -= 1.0 / tau[i]
    return M


def _relaxed_time(M):
    """A time after which the free layer has relaxed to round-off: expm(M s)
    for s beyond it is expm(M cap) (a flight of 1e58 s made expm overflow)."""
    lam = np.abs(np.linalg.eigvals(M).real)
    lam = lam[lam > 0]
    return 800.0 / lam.min() if lam.size else np.inf


def _propagate(M, s, cap):
    return expm(M * min(s, cap))


def _check_landing(out, xc, vc, g, s, v, k0, m, si, after=False):
    """The landing point is the difference of the flight's terms: its rounding
    must stay far below the next penetration (~ v/omega0), or the next contact
    starts from noise (g = 1e-226: 1 cm flights, 1e-118 m contacts)."""
    err = np.finfo(float).eps * (abs(xc) + abs(vc) * s + 0.5 * g * s * s)
    pen = v / np.sqrt(k0 / m)
    if not err <= 1e-8 * pen:
        n = len(out.bounces) + (0 if after else 1)
        raise ValueError(
            f"drop_test: the flight after bounce {n} is too long for double precision "
            f"(m={si[0]:.6g}, h0={si[1]:.6g}, g={si[2]:.6g}): the landing point is known to "
            f"{err / pen:.3g} of the next penetration")


def _stored(kinf, k, z):
    return 0.5 * kinf * z[0] ** 2 + float(np.sum(z[1:] ** 2 / (2 * k))) if len(k) else \
        0.5 * kinf * z[0] ** 2


#: Bounce fields and their units as powers of (time, mass, length)
_BOUNCE_UNITS = {"start_time": (1, 0, 0), "impact_velocity": (-1, 0, 1),
                 "initial_penetration": (0, 0, 1), "duration": (1, 0, 0), "restitution": (0, 0, 0),
                 "max_force": (-2, 1, 1), "max_displacement": (0, 0, 1), "flight_time": (1, 0, 0),
                 "kinetic_in": (-2, 1, 2), "kinetic_out": (-2, 1, 2), "gravity_work": (-2, 1, 2),
                 "stored_in": (-2, 1, 2), "stored_out": (-2, 1, 2),
                 "dissipated_contact": (-2, 1, 2), "dissipated_flight": (-2, 1, 2)}


def _scalar_min_velocity(min_velocity):
    """``min_velocity`` [m/s] validated: a scalar >= 0 (an array is a ValueError
    naming it; it was ``only 0-dimensional arrays ...`` in the scaled path)."""
    vmin = as_param(min_velocity, "min_velocity", allow_zero=True, unit="m/s")
    if vmin.ndim:
        raise ValueError(f"drop_test takes a scalar min_velocity, got an array of shape "
                         f"{vmin.shape}")
    return float(vmin)


def _in_units(model, m, h0, g, min_velocity):
    """The drop test in units of time 2^eT ~ 1/omega0, mass 2^eM ~ m and length
    2^eL ~ max(v0/omega0, g/omega0^2) (exact) when its magnitudes leave 2^+-100 (m = 7e128 kg:
    the contact search did not end); ``None`` inside that box."""
    if not isinstance(model, LinearModel) or np.ndim(model.to_prony().kinf):
        return None
    try:
        m, h0, g = (float(as_param(v, n, unit=u)) for v, n, u in
                    ((m, "m", "kg"), (h0, "h0", "m"), (g, "g", "m/s^2")))
    except (TypeError, ValueError):
        return None                          # _drop_test reports it
    p = model.to_prony()
    kinf, b, k, tau = float(p.kinf), float(p.b), p.k.astype(float), p.tau.astype(float)
    with np.errstate(all="ignore"):
        lm, lk0 = np.log2(m), np.log2(kinf + k.sum())
        lT = 0.5 * (lm - lk0)
        lL = max(0.5 * (np.log2(2.0 * g) + np.log2(h0)) + lT, np.log2(g) + 2 * lT)
    if max(abs(lm), abs(lk0), abs(lT), abs(lL)) < 100 or not np.isfinite(lL):
        return None
    eT, eM, eL = (int(round(float(x))) for x in (lT, lm, lL))
    check_time_scales(model, m)
    sk = 2 * eT - eM
    unit_model = Prony(np.ldexp(kinf, sk), list(np.ldexp(k, sk)), list(np.ldexp(tau, -eT)),
                       b=np.ldexp(b, eT - eM))
    mv = None if min_velocity is None else _scalar_min_velocity(min_velocity) * 2.0 ** (eT - eL)
    return (unit_model, np.ldexp(m, -eM), np.ldexp(h0, -eL), np.ldexp(g, 2 * eT - eL), mv,
            (eT, eM, eL), (m, h0, g))


def drop_test(model: Any, m: ArrayLike, h0: ArrayLike, g: ArrayLike = STANDARD_GRAVITY,
              max_bounces: int = 20, min_velocity: ArrayLike | None = None) -> "DropTestResult":
    units = _in_units(model, m, h0, g, min_velocity)
    with np.errstate(over="ignore", invalid="ignore"):
        if units is None:
            out = _drop_test(model, m, h0, g, max_bounces, min_velocity)
        else:
            unit_model, mu, h0u, gu, mvu, (eT, eM, eL), (m_si, h0_si, g_si) = units
            out = _drop_test(unit_model, mu, h0u, gu, max_bounces, mvu, checked=True,
                             si=(m_si, h0_si, g_si))
            for bo in out.bounces:
                for f, (a, bm, c) in _BOUNCE_UNITS.items():
                    setattr(bo, f, float(np.ldexp(getattr(bo, f), a * eT + bm * eM + c * eL)))
            out.model, out.m, out.h0, out.g = model, m_si, h0_si, g_si
    # a quantity beyond the double range became inf or NaN: an error naming the
    # inputs, never a result (inf only as documented: no rebound, endless creep)
    creep = float(model.to_prony().kinf) == 0
    for i, bo in enumerate(out.bounces):
        last = not bo.rebound
        for f in Bounce.__dataclass_fields__:
            val = getattr(bo, f)
            if last and f in ("flight_time", "dissipated_flight"):
                continue                          # nan: no flight after the last contact
            ok_inf = last and (f == "duration" or (creep and f in (
                "gravity_work", "dissipated_contact", "max_displacement")))
            if np.isnan(val) or (np.isinf(val) and not ok_inf):
                raise ValueError(f"drop_test: {f} of bounce {i + 1} is not representable in "
                                 f"double precision for m={out.m:.6g}, h0={out.h0:.6g}, "
                                 f"g={out.g:.6g} and model {model!r} (they leave the "
                                 "floating-point range; rescale them, e.g. use other units)")
    return out


drop_test.__doc__ = r"""Follow a drop-weight impactor through repeated bounces on a linear layer.

    Parameters
    ----------
    model : LinearModel
    m : float
        Impactor mass [kg].
    h0 : float
        Drop height above the undeformed surface [m].
    g : float
        Gravity [m/s^2], ``> 0``.
    max_bounces : int
        Largest number of contacts followed.
    min_velocity : float, optional
        Stop (outcome ``"rest"``) when an impact velocity falls below this
        [m/s]; default ``1e-6 * sqrt(2 g h0)``.

    Returns
    -------
    DropTestResult
        ``bounces``: one :class:`Bounce` per contact; ``outcome``: ``"rest"``
        when the last contact has no rebound (plastic impact) or the bounces
        have died out, ``"max_bounces"`` otherwise.
    """


def _drop_test(model, m, h0, g, max_bounces, min_velocity, checked=False, si=None):
    if not isinstance(model, LinearModel):
        raise ValueError(f"model must be a linear viscoimpact model, got {type(model).__name__}")
    vals = {}
    for name, val, unit in (("m", m, "kg"), ("h0", h0, "m"), ("g", g, "m/s^2")):
        arr = as_param(val, name, unit=unit)
        if arr.ndim:
            raise ValueError(f"drop_test takes a scalar {name}, got an array of shape "
                             f"{arr.shape} (loop over the cases)")
        vals[name] = float(arr)
    m, h0, g = vals["m"], vals["h0"], vals["g"]
    if not (isinstance(max_bounces, (int, np.integer)) and not isinstance(max_bounces, bool)
            and max_bounces >= 1):
        raise ValueError(f"max_bounces must be an integer >= 1, got {max_bounces!r}")
    p = model.to_prony()
    if p.kinf.ndim:
        raise ValueError("drop_test takes scalar model parameters (loop over arrays)")
    if not checked:                      # (in units of _in_units: checked in SI)
        check_time_scales(model, m)
    kinf, b = float(p.kinf), float(p.b)
    k, tau = p.k.astype(float), p.tau.astype(float)
    merged = merge_branches(k[None], tau[None])     # equal relaxation times: one branch
    if merged is not None:
        k, tau = merged[0][1][0], merged[0][2][0]
    # a branch below round-off of the stiffness changes nothing but its own
    # force, which is then all round-off (k = 1e-308: the surface ran away)
    keep = k > 1e-16 * (kinf + k.sum())
    k, tau = k[keep], tau[keep]
    # a branch relaxing > 1e16 times faster than the contact is its dashpot
    # k_i tau_i to round-off (F_i = k_i tau_i v); kept as a branch, the partial
    # fractions of a contact from a disturbed layer (rates 1e95 beside 1e3 /s)
    # gave it F_i = 1.6e60 N for ~1e-91 and a max_force of 1.6e141 N
    # (fuzz_library seed 157, input 69330)
    fast = tau * np.sqrt((kinf + k.sum()) / m) < 1e-16
    if fast.any():
        b += float(np.sum(k[fast] * tau[fast]))
        k, tau = k[~fast], tau[~fast]
    n = len(k)
    v = float(derived("v0 = sqrt(2 g h0)", "m/s", lambda: np.sqrt(2.0 * g) * np.sqrt(h0),
                      h0=h0, g=g))
    if min_velocity is None:
        vmin = 1e-6 * v
    else:
        vmin = _scalar_min_velocity(min_velocity)
    z = np.zeros(n + 1)                    # layer state (x_s, F_i)
    t = np.sqrt(2.0) * np.sqrt(h0) / np.sqrt(g)     # time of first contact
    # a dashpot that relaxes the free layer faster than 1e100 /s is its b -> 0
    # limit: the constraint kinf x_s + sum F_i = 0 (M overflowed for b = 1e-297)
    b_free = 0.0 if b > 0 and (kinf + k.sum()) / b > 1e100 else b
    M = _flight_matrix(kinf, b_free, k, tau)
    cap = _relaxed_time(M)
    out = DropTestResult(model=model, m=m, h0=h0, g=g)
    for _ in range(max_bounces):
        fresh = not z.any()                  # an undisturbed layer: the factored numerator
        sol = LinearImpactSolution(np.array([kinf]), np.array([b]), k[None], tau[None],
                                   np.array([m]), np.array([v]), np.array([g]),
                                   x0=None if fresh else z[:1].copy(),
                                   F0=None if fresh else z[None, 1:].copy())
        x = sol.x
        xd = x.derivative()
        F = sol.force()
        dF = F.derivative()
        ev = find_events(F, dF, x, xd, F, dF, dF.derivative())
        tc = float(ev["t_c"][0])
        eb = energy_balance(sol, np.array([tc]))
        bounce = dict(start_time=t, impact_velocity=v, initial_penetration=float(z[0]),
                      duration=tc, max_force=float(ev["F_M"][0]),
                      max_displacement=float(ev["x_m"][0]),
                      kinetic_in=0.5 * m * v * v, stored_in=_stored(kinf, k, z),
                      gravity_work=float(eb.gravity_work[0]),
                      kinetic_out=float(eb.kinetic_at_separation[0]),
                      stored_out=float(eb.stored_at_separation[0]),
                      dissipated_contact=float(eb.dissipated[0]))
        if not np.isfinite(tc):
            out.bounces.append(Bounce(restitution=0.0, flight_time=np.nan,
                                      dissipated_flight=np.nan, **bounce))
            out.outcome = "rest"
            return out
        st = sol.state(np.array([tc]))[0]
        xc, vc = st[0], st[1]
        zc = np.r_[xc, st[2:]]
        if b_free == 0 and n:
            # without a parallel dashpot the free layer keeps kinf x_s + sum F_i = 0
            # (the force is zero at separation); its round-off would drift the
            # surface at r/(k_i tau_i) for the whole flight (1e206 m in a flight
            # of 1e226 s under g = 1e-226 m/s^2): put it on the constraint
            zc[1:] -= (kinf * zc[0] + zc[1:].sum()) * k / k.sum()
        # flight: impactor x_i = xc + vc s + g s^2/2 ; surface from expm(M s) zc
        def gap(s):
            return (_propagate(M, s, cap) @ zc)[0] - (xc + vc * s + 0.5 * g * s * s)
        T_up = -2.0 * vc / g                # flight time onto a surface that stayed put
        _check_landing(out, xc, vc, g, T_up, -vc, kinf + k.sum(), m, si or (m, h0, g))
        scale = abs(xc) + abs(vc) * T_up
        s_lo = s_hi = None
        h, s_cur, z_cur, opened = T_up / 256.0, 0.0, zc.copy(), False
        for _ in range(12):                 # windows of 512 exact steps, growing 4x
            E = _propagate(M, h, cap)
            for _ in range(512):
                z_next = E @ z_cur
                s_next = s_cur + h
                gval = z_next[0] - (xc + vc * s_next + 0.5 * g * s_next * s_next)
                if not np.isfinite(gval):
                    raise ValueError(
                        f"drop_test: the flight after bounce {len(out.bounces) + 1} leaves the "
                        "double-precision range (m={:.6g}, h0={:.6g}, g={:.6g})".format(
                            *(si or (m, h0, g))))
                if gval > 1e-9 * scale:
                    opened = True
                elif opened and gval <= 0:
                    s_lo, s_hi = s_cur, s_next
                    break
                s_cur, z_cur = s_next, z_next
            if s_hi is not None:
                break
            h *= 4.0
        bounce["restitution"] = -vc / v
        if s_hi is None:
            raise RuntimeError("the impactor did not meet the layer again; this should not "
                               "happen for a linear layer under gravity")
        lo, hi = s_lo, s_hi
        # the stepped propagation and gap()'s direct one differ by round-off: when the step
        # before the landing ends within 1e-9 scale of the surface, gap(lo) can come out <= 0
        # (and gap(hi) >= 0); widen the bracket by whole steps (seen on Maxwell layers)
        for _ in range(4):
            if gap(lo) > 0 or lo - h <= 0:
                break
            lo -= h
        for _ in range(4):
            if gap(hi) < 0:
                break
            hi += h
        s_hit = brentq(gap, lo, hi, xtol=1e-15 * hi, rtol=1e-15, maxiter=200)
        z_new = _propagate(M, s_hit, cap) @ zc
        # a layer that has recovered fully during a long flight (Kelvin-Voigt: x_s ~ e^-700)
        # is left with subnormal numbers, which the exact solution's scaling turns into NaN
        z_new[np.abs(z_new) < np.finfo(float).tiny] = 0.0
        bounce["flight_time"] = s_hit
        bounce["dissipated_flight"] = _stored(kinf, k, zc) - _stored(kinf, k, z_new)
        out.bounces.append(Bounce(**bounce))
        v = vc + g * s_hit
        z = z_new
        t = t + tc + s_hit
        if v < vmin:
            out.outcome = "rest"
            return out
        _check_landing(out, xc, vc, g, s_hit, v, kinf + k.sum(), m, si or (m, h0, g),
                       after=True)
    out.outcome = "max_bounces"
    return out
