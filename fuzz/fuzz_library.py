"""Fuzzing of the Python API of viscoimpact (issue 14).

Every public entry point of the library core -- the constructors of the
linear models and their conversions, ``impact`` and every quantity of its
result, ``drop_test``, ``critical_velocity`` and the critical ``eps0`` of the
formulas, ``v0_from_drop_height``, ``sweep`` and ``monte_carlo`` and their
parameters, the closed forms of ``viscoimpact.formulas`` -- is called with
valid arguments of which one to three are replaced by random values of every
kind: text, ``bool``, ``None``, ``Decimal``, ``Fraction``, ``datetime64``,
``timedelta64``, complex scalars and arrays, lists (nested, ragged, mixed),
numpy arrays of every dtype and shape, pint Quantities of the right and of a
wrong dimension, ``10**400``, ``+-1e308``, ``5e-324``, ``nan``, ``inf`` ...

The contract checked for each input (warnings are errors, a watchdog alarm
catches hangs):

* the call returns a finite and sane result (no NaN; ``inf`` only where it
  is a documented limit: the duration of an impact without rebound, the time
  of a supremum reached as t -> inf, the penetration of endless creep, the
  critical velocity of a layer that never rebounds ...), or
* it raises ``ValueError`` or ``TypeError`` whose message names a parameter
  of the call;
* nothing else: any other exception, any warning, a hang (> ``--hang``
  seconds) is a problem, reported with the call that caused it.

Usage::

    python3 fuzz/fuzz_library.py --n 100000 --seed 1 [--entry NAME] [--hang 60]

``--list`` prints the entry points.  The test suite runs a seeded slice
(``tests/test_fuzz_library.py``).
"""

from __future__ import annotations

import argparse
import datetime
import math
import random
import re
import signal
import sys
import time
import traceback
import warnings
from decimal import Decimal
from fractions import Fraction

import numpy as np

import viscoimpact as vi

try:
    import pint
    UREG = pint.UnitRegistry()
except ImportError:  # pragma: no cover - pint is a dependency
    UREG = None

G = 9.80665


# ---------------------------------------------------------------------------
# random values
# ---------------------------------------------------------------------------
EXTREME = [0.0, -0.0, 1.0, -1.0, 1e308, -1e308, 1.7976931348623157e308, 5e-324, -5e-324,
           1e-308, 2.2250738585072014e-308, 1e-300, 1e300, 1e-100, 1e100, 1e-16, 1 - 1e-16,
           1 + 1e-16, 0.5, 2.0, math.nan, -math.nan, math.inf, -math.inf, 3.0, 1e-8, 1e8]
TEXT = ["1e5", "0.1", "", " ", "abc", "nan", "inf", "1,5", "10 g", "\x00", "١", "1e400"]
#: units by dimension, for Quantities of the right and of a wrong dimension
UNITS = {"kg": ["g", "kg", "mg", "lb", "t"], "m": ["m", "mm", "um", "inch", "km"],
         "s": ["s", "ms", "us", "min", "hour"], "m/s": ["m/s", "mm/s", "km/h", "mph"],
         "m/s^2": ["m/s**2", "mm/s**2", "g0", "ft/s**2"], "N/m": ["N/m", "kN/mm", "MN/m", "lbf/inch"],
         "N s/m": ["N*s/m", "kN*s/m", "kg/s", "N*ms/mm"], "": ["dimensionless", "percent", "ppm"],
         "N": ["N", "kN", "lbf"]}
WRONG = ["degC", "J", "Pa", "m**2", "rad/s", "A", "mol", "kg*m", "1/s", "N"]


def rnd_number(r, good):
    """A plain value: mostly near the good one, often extreme."""
    k = r.random()
    if k < 0.3:
        return good * 10.0 ** r.uniform(-3, 3)
    if k < 0.55:
        return r.choice(EXTREME)
    if k < 0.65:           # in two factors: 10.0 ** 320 is an OverflowError, a product inf
        e = r.uniform(-320, 320)
        return good * 10.0 ** (0.5 * e) * 10.0 ** (0.5 * e)
    if k < 0.72:
        return -abs(good) * r.random()
    if k < 0.8:
        return int(r.choice([0, 1, 2, 3, 7, 10 ** 3, 10 ** 20, 10 ** 308, 10 ** 309, 10 ** 400,
                             -(10 ** 400)]))
    if k < 0.86:
        return np.float32(good) if r.random() < 0.5 else np.longdouble(good) * np.longdouble(
            r.choice([1.0, 1e300, 1e-300]))
    if k < 0.93:
        return np.int64(r.choice([0, 1, 5, -3, 2 ** 62]))
    return good


def rnd_value(r, good, unit):
    """A random value of any kind for a parameter whose good value is ``good``
    (a float in SI) and whose SI unit is ``unit``."""
    k = r.random()
    if k < 0.35:
        return rnd_number(r, good)
    if k < 0.42:
        return r.choice(TEXT)
    if k < 0.46:
        return r.choice([True, False, np.bool_(True), None])
    if k < 0.52:
        c = r.random()
        if c < 0.3:
            return Decimal(repr(good)) if r.random() < 0.7 else Decimal(r.choice(
                ["NaN", "sNaN", "Infinity", "-Infinity", "1e400", "1e-400", "-0", "0.1"]))
        if c < 0.6:
            return Fraction(good).limit_denominator(10 ** r.randint(1, 12)) if r.random() < 0.7 \
                else Fraction(r.choice([10 ** 400, 1]), r.choice([1, 10 ** 400, 3]))
        return r.choice([np.datetime64("2020-01-01"), np.timedelta64(5, "ms"),
                         np.array([1, 2], dtype="timedelta64[s]"), datetime.timedelta(1),
                         datetime.date(2020, 1, 1)])
    if k < 0.58:
        return r.choice([complex(good, 0), complex(good, 1e-9), np.complex128(good),
                         np.array([good, good + 1j]), np.array([good + 0j])])
    if k < 0.68:
        # sequences
        c = r.random()
        if c < 0.25:
            return [good] * r.randint(0, 3)
        if c < 0.4:
            return [[good, good], [good]]                        # ragged
        if c < 0.55:
            return [good, r.choice(["x", None, True, 1j, [good]])]  # mixed
        if c < 0.7:
            return (good, rnd_number(r, good))
        if c < 0.85:
            return np.array([good, rnd_number(r, good)], dtype=object)
        return {"value": good}
    if k < 0.78:
        # numpy arrays
        shape = r.choice([(), (1,), (2,), (3,), (2, 1), (1, 3), (0,), (2, 2)])
        dtype = r.choice([float, float, np.float32, np.int64, np.uint8, object, np.longdouble])
        base = np.full(shape, good)
        if r.random() < 0.3 and base.size:
            base.reshape(-1)[r.randrange(base.size)] = r.choice(EXTREME)
        try:
            with np.errstate(all="ignore"), warnings.catch_warnings():
                warnings.simplefilter("ignore")
                return base.astype(dtype)
        except (OverflowError, ValueError):
            return base
    if k < 0.95 and UREG is not None:
        # pint Quantities
        c = r.random()
        if c < 0.6:
            u = r.choice(UNITS.get(unit, ["dimensionless"]))
            q = UREG.Quantity(good, unit.replace("^", "**").replace(" ", "*") or "dimensionless")
            try:
                mag = q.to(u).magnitude
            except Exception:
                mag = good
            if r.random() < 0.25:
                mag = np.array([mag, mag * 1.5])
            if r.random() < 0.2:
                mag = rnd_number(r, float(np.ravel(mag)[0]))
            try:
                return UREG.Quantity(mag, u)
            except Exception:
                return UREG.Quantity(good, "dimensionless")
        if c < 0.9:
            return UREG.Quantity(good, r.choice(WRONG))
        return [UREG.Quantity(good, r.choice(UNITS.get(unit, ["dimensionless"])))] * 2
    return good


# ---------------------------------------------------------------------------
# the entry points: name -> (parameters (name, good, unit), call)
# ---------------------------------------------------------------------------
def _good_models(r):
    k0 = 10.0 ** r.uniform(2, 7)
    m = 10.0 ** r.uniform(-2, 1)
    w0 = math.sqrt(k0 / m)
    eta = 10.0 ** r.uniform(-3, 1)
    return k0, m, w0, eta


def _model(r, kind, vals):
    """A model of the given kind from the parameter values (possibly fuzzed)."""
    if kind == "kv":
        return vi.KelvinVoigt(vals["k"], vals["b"])
    if kind == "maxwell":
        return vi.Maxwell(vals["k"], vals["b"])
    if kind == "sls":
        return vi.StandardSolid(vals["k0"], vals["kinf"], vals["tau"])
    return vi.Prony(vals["kinf"], [vals["k1"], vals["k2"]], [vals["tau1"], vals["tau2"]],
                    b=vals["b"])


def _model_params(r, kind):
    k0, m, w0, eta = _good_models(r)
    if kind == "kv":
        return [("k", k0, "N/m"), ("b", 2 * eta * math.sqrt(k0 * m), "N s/m")], m, w0
    if kind == "maxwell":
        return [("k", k0, "N/m"), ("b", math.sqrt(k0 * m) / (2 * eta), "N s/m")], m, w0
    if kind == "sls":
        rho = r.uniform(0.01, 0.99)
        return [("k0", k0, "N/m"), ("kinf", rho * k0, "N/m"),
                ("tau", 10.0 ** r.uniform(-1.5, 1.5) / w0, "s")], m, w0
    rho = r.uniform(0.0, 0.9)
    tau1 = 10.0 ** r.uniform(-1.5, 1.5) / w0
    tau2 = tau1 if r.random() < 0.2 else 10.0 ** r.uniform(-1.5, 1.5) / w0
    return [("kinf", rho * k0, "N/m"), ("k1", 0.5 * (1 - rho) * k0, "N/m"),
            ("k2", 0.5 * (1 - rho) * k0, "N/m"), ("tau1", tau1, "s"), ("tau2", tau2, "s"),
            ("b", r.choice([0.0, eta * math.sqrt(k0 * m)]), "N s/m")], m, w0


KINDS = ("kv", "maxwell", "sls", "prony")
#: names under which a model parameter may appear in a message
ALIASES = {"k1": ("k[0]", "k1", "k"), "k2": ("k[1]", "k2", "k"), "tau1": ("tau[0]", "tau"),
           "tau2": ("tau[1]", "tau")}


class Input:
    """One generated call: entry name, parameters (name -> value), the names
    that were fuzzed, and the thunk."""

    def __init__(self, entry, params, fuzzed, thunk, check):
        self.entry, self.params, self.fuzzed, self.thunk, self.check = (
            entry, params, fuzzed, thunk, check)

    def describe(self):
        return f"{self.entry}({', '.join(f'{k}={_short(v)}' for k, v in self.params.items())})"


def _short(v, n=80):
    s = repr(v)
    return s if len(s) <= n else s[:n - 3] + "..."


def _fuzz(r, spec, nmax=3):
    """Values for the parameters ``spec`` [(name, good, unit)], 1..nmax fuzzed."""
    vals = {name: good for name, good, _ in spec}
    names = [name for name, _, _ in spec]
    fuzzed = r.sample(names, min(len(names), r.randint(1, nmax)))
    for name, good, unit in spec:
        if name in fuzzed:
            vals[name] = rnd_value(r, good, unit)
    return vals, fuzzed


# -- result checks --------------------------------------------------------------
def _arr(x):
    return np.asarray(x, dtype=float)


def _no_nan(name, x):
    a = _arr(x)
    if np.isnan(a).any():
        raise AssertionError(f"{name} is NaN")
    return a


def check_model(model):
    p = model.to_prony()
    for a in (p.kinf, p.b, p.k, p.tau):
        if not np.all(np.isfinite(a)):
            raise AssertionError(f"model parameter not finite: {model!r}")
    if np.any(p.kinf < 0) or np.any(p.k <= 0) or np.any(p.tau <= 0) or np.any(p.b < 0):
        raise AssertionError(f"model parameter out of range: {model!r}")


def check_impact(res):
    dur = _no_nan("duration", res.duration)
    reb = np.asarray(res.rebound)
    if not np.array_equal(np.isfinite(dur), reb):
        raise AssertionError("rebound flag disagrees with the duration")
    e = _no_nan("restitution", res.restitution)
    if not np.all(np.isfinite(e)) or np.any(e < 0):
        raise AssertionError(f"restitution {e}")
    if np.any((e != 0) & ~reb):
        raise AssertionError("restitution without rebound")
    for q in ("max_displacement", "time_of_max_displacement", "max_force", "time_of_max_force"):
        a = _no_nan(q, getattr(res, q))
        if np.any(a < 0):
            raise AssertionError(f"{q} < 0: {a}")
    if not np.all(np.isfinite(_arr(res.max_force))):
        raise AssertionError("max_force not finite")
    xm = _arr(res.max_displacement)
    kinf0 = np.asarray(res.model.to_prony().kinf) == 0 if hasattr(res.model, "to_prony") else True
    creep = ~reb & (np.asarray(res.g) > 0) & kinf0
    if np.any(np.isinf(xm) & ~creep):
        raise AssertionError("max_displacement inf without endless creep")
    if np.any(np.isfinite(dur) & (dur <= 0)):
        raise AssertionError("duration <= 0")


def check_finite_or_documented_inf(name, x):
    _no_nan(name, x)


# -- the entry points -------------------------------------------------------------
def gen_model(r):
    kind = r.choice(KINDS)
    spec, _, _ = _model_params(r, kind)
    vals, fuzzed = _fuzz(r, spec)
    return Input(f"model.{kind}", vals, fuzzed, lambda: _model(r, kind, vals), check_model)


def gen_model_methods(r):
    kind = r.choice(("kv", "maxwell", "sls"))
    spec, m, w0 = _model_params(r, kind)
    mspec = spec + [("m", m, "kg")]
    vals, fuzzed = _fuzz(r, mspec)

    def call():
        mod = _model(r, kind, vals)
        out = []
        if kind == "kv":
            out += [mod.omega0(vals["m"]), mod.eta(vals["m"])]
        elif kind == "maxwell":
            out += [mod.omega0(vals["m"]), mod.zeta(vals["m"]), mod.tau]
        else:
            out += [mod.Lambda(vals["m"]), mod.rho, *mod.to_kelvin(), *mod.to_maxwell()]
        out += [mod.instantaneous_stiffness, mod.equilibrium_stiffness,
                mod.relaxation_stiffness(np.array([0.0, 1.0 / w0]))]
        return out

    def check(out):
        for i, a in enumerate(out):
            a = _no_nan(f"output {i}", a)
            if not np.all(np.isfinite(a)):
                raise AssertionError(f"output {i} not finite: {a}")
    return Input(f"methods.{kind}", vals, fuzzed, call, check)


def gen_from_forms(r):
    form = r.choice(("kelvin", "maxwell"))
    k0, m, w0, eta = _good_models(r)
    if form == "kelvin":
        spec = [("k1", k0, "N/m"), ("k2", 0.3 * k0, "N/m"), ("b", 0.1 * math.sqrt(k0 * m), "N s/m")]
    else:
        spec = [("kappa1", 0.3 * k0, "N/m"), ("kappa2", 0.7 * k0, "N/m"),
                ("beta", 0.1 * math.sqrt(k0 * m), "N s/m")]
    vals, fuzzed = _fuzz(r, spec)
    fn = vi.StandardSolid.from_kelvin if form == "kelvin" else vi.StandardSolid.from_maxwell
    return Input(f"StandardSolid.from_{form}", vals, fuzzed,
                 lambda: fn(*vals.values()), check_model)


def gen_impact(r):
    kind = r.choice(KINDS)
    spec, m, w0 = _model_params(r, kind)
    use_h0 = r.random() < 0.3
    v0 = 10.0 ** r.uniform(-2, 1)
    g_good = r.choice([0.0, G, 10.0 ** r.uniform(-1, 3)])
    ispec = spec + [("m", m, "kg"), ("h0" if use_h0 else "v0", (v0 * v0 / (2 * G)) if use_h0
                                     else v0, "m" if use_h0 else "m/s")]
    if r.random() < 0.7:
        ispec.append(("g", g_good if g_good else G, "m/s^2"))
    vals, fuzzed = _fuzz(r, ispec)
    sep = r.choice(["force", "force", "overlap"]) if r.random() > 0.03 else \
        r.choice(["Force", "", None, 1, ["force"], np.array(["force"])])
    vals["separation"] = sep
    extra = r.choice(["none", "energy", "restitution", "history", "dict"])
    t_good = 1.0 / w0

    def call():
        mod = _model(r, kind, vals)
        kw = {k: vals[k] for k in ("v0", "h0", "g") if k in vals}
        res = vi.impact(mod, vals["m"], separation=sep, **kw)
        out = [res]
        if extra == "energy":
            eb = res.energy
            out.append(("energy", [eb.initial_kinetic, eb.gravity_work, eb.kinetic_at_separation,
                                   eb.stored_at_separation, eb.dissipated, eb.residual,
                                   eb.dissipated_fraction]))
        elif extra == "restitution":
            out.append(("restitution", [res.restitution_impulse, res.restitution_energy]))
        elif extra == "history":
            t = rnd_value(r, t_good, "s") if r.random() < 0.5 else np.array([0.0, t_good, 3 * t_good])
            vals["t"] = t
            out.append(("history", [res.displacement(t), res.velocity(t), res.force(t)]))
        else:
            res.to_dict()
            str(res)
        return out

    def check(out):
        check_impact(out[0])
        if len(out) > 1:
            what, arrs = out[1]
            for i, a in enumerate(arrs):
                a = _no_nan(f"{what}[{i}]", a)
                if what != "energy" and not np.all(np.isfinite(a)):
                    raise AssertionError(f"{what}[{i}] not finite")
    params = dict(vals)
    return Input(f"impact.{kind}", params, fuzzed, call, check)


def gen_far_rates(r):
    """A linear layer whose rates are far apart (fuzz_library seed 145: rates
    1e85-1e91 apart hung, overflowed F'' and gave a wrong force): relaxation
    times tau_i 1e-45 .. 1 times 1/sqrt(k0/m), masses up to 1e190 kg, v0
    down to 5e-324 m/s (from rest), gravity up to 1e20 m/s^2; values near the
    bounds of the domain give a ValueError naming a rate.  Not (yet) branches
    relaxing far *slower* than the contact oscillates: under gravity, from
    rest, a force touching zero once per period for 1e8+ periods, whose
    maximum penetration comes after them, still exhausts the grid of the
    event search (a RuntimeError after > 60 CPU-s; open).  Besides the
    contract: where every branch relaxes > 1e20 times faster than sqrt(k0/m)
    and sqrt(kinf/m), without gravity, the branches are the dashpot
    b + sum k_i tau_i (to round-off): the impact must be that of the
    Kelvin-Voigt layer (kinf, b + sum k_i tau_i) (its closed forms) to 1e-8."""
    n = r.choice([1, 2, 2, 3])
    k0 = 10.0 ** r.uniform(2, 7)
    m = 10.0 ** r.uniform(-2, 190)
    w0 = math.sqrt(k0 / m)
    rho = r.uniform(0.05, 0.95)
    kinf = rho * k0
    ks = [(1 - rho) * k0 / n] * n
    base = 10.0 ** r.uniform(-45, 0) / w0
    taus = [base * (r.choice([1.1, 10.0 ** r.uniform(-3, 3)]) if i else 1.0) for i in range(n)]
    b = r.choice([0.0, 0.0, 10.0 ** r.uniform(-3, 1) * math.sqrt(k0 * m)])
    v0 = r.choice([10.0 ** r.uniform(-3, 1), 5e-324])
    g = r.choice([0.0, 0.0, G, 10.0 ** r.uniform(-2, 20)])
    use_h0 = g > 0 and v0 != 5e-324 and r.random() < 0.3
    sep = r.choice(["force", "force", "overlap"])
    params = dict(kinf=kinf, k=ks, tau=taus, b=b, m=m, separation=sep, g=g)
    params["h0" if use_h0 else "v0"] = v0 * v0 / (2 * g) if use_h0 else v0
    sls = n == 1 and b == 0 and r.random() < 0.5
    if sls:
        params["model"] = "StandardSolid(k0, kinf, tau[0])"

    def call():
        mod = vi.StandardSolid(k0, kinf, taus[0]) if sls else vi.Prony(kinf, ks, taus, b=b)
        kw = {q: params[q] for q in ("v0", "h0", "g") if q in params}
        return vi.impact(mod, m, separation=sep, **kw)

    def check(res):
        check_impact(res)
        if g == 0 and sep == "force" and max(taus) * w0 < 1e-20:
            b_eff = b + sum(k_ * t_ for k_, t_ in zip(ks, taus))
            kv = vi.impact(vi.KelvinVoigt(kinf, b_eff), m, params["v0"])
            tc = float(kv.duration) if math.isfinite(float(kv.duration)) else 1.0 / w0
            for q in ("duration", "restitution", "max_displacement", "max_force",
                      "time_of_max_displacement", "time_of_max_force"):
                a, e = float(getattr(res, q)), float(getattr(kv, q))
                scale = tc if q.startswith("time") or q == "duration" else abs(e)
                # (a subnormal result has fewer digits: a few of its ulps)
                if not (a == e or abs(a - e) <= 1e-8 * max(scale, abs(e)) + 1e-321):
                    raise AssertionError(f"{q} = {a!r}, its dashpot limit {e!r}")
    return Input("impact.far_rates", params, [], call, check)


def gen_drop_test(r):
    kind = r.choice(KINDS)
    spec, m, w0 = _model_params(r, kind)
    dspec = spec + [("m", m, "kg"), ("h0", 10.0 ** r.uniform(-3, -1), "m"), ("g", G, "m/s^2")]
    vals, fuzzed = _fuzz(r, dspec)
    mb = r.choice([3, 5, 1, 0, -1, 2.5, True, "3", None, np.int64(4)]) if r.random() < 0.2 else 4
    mv = None if r.random() < 0.8 else rnd_value(r, 1e-3, "m/s")
    vals["max_bounces"], vals["min_velocity"] = mb, mv

    def call():
        mod = _model(r, kind, vals)
        return vi.drop_test(mod, vals["m"], vals["h0"], vals["g"], max_bounces=mb,
                            min_velocity=mv)

    def check(res):
        if res.outcome not in ("rest", "max_bounces") or not res.bounces:
            raise AssertionError(f"outcome {res.outcome!r}, {len(res.bounces)} bounces")
        tab = res.table()
        for key, a in tab.items():
            if key in ("flight_time", "dissipated_flight"):
                continue                          # nan after the last contact (documented)
            _no_nan(key, a)
        _no_nan("total_dissipated", res.total_dissipated)
    return Input(f"drop_test.{kind}", vals, fuzzed, call, check)


def gen_critical(r):
    which = r.choice(("velocity", "velocity", "kv_eps0", "maxwell_eps0"))
    if which == "velocity":
        kind = r.choice(KINDS)
        spec, m, w0 = _model_params(r, kind)
        cspec = spec + [("m", m, "kg"), ("g", G, "m/s^2")]
        vals, fuzzed = _fuzz(r, cspec)

        def call():
            return vi.critical_velocity(_model(r, kind, vals), vals["m"], vals["g"])
        entry = f"critical_velocity.{kind}"
    else:
        name = "eta" if which == "kv_eps0" else "zeta"
        good = 10.0 ** r.uniform(-9, 1)
        vals, fuzzed = _fuzz(r, [(name, good, "")], 1)
        fn = vi.kelvin_voigt_critical_eps0 if which == "kv_eps0" else vi.maxwell_critical_eps0

        def call():
            return fn(vals[name])
        entry = fn.__name__

    def check(v):
        a = _no_nan("v0*", v)
        if np.any(a < 0):
            raise AssertionError(f"negative: {a}")
    return Input(entry, vals, fuzzed, call, check)


def gen_v0_from_drop_height(r):
    vals, fuzzed = _fuzz(r, [("h0", 0.05, "m"), ("g", G, "m/s^2")])

    def check(v):
        a = _no_nan("v0", v)
        if not np.all(np.isfinite(a)) or np.any(a <= 0):
            raise AssertionError(f"v0 {a}")
    return Input("v0_from_drop_height", vals, fuzzed,
                 lambda: vi.v0_from_drop_height(vals["h0"], vals["g"]), check)


def gen_sweep(r):
    k0, m, w0, eta = _good_models(r)
    spec = [("k0", k0, "N/m"), ("kinf", 0.3 * k0, "N/m"), ("tau", 1.0 / w0, "s"),
            ("m", m, "kg"), ("v0", 1.0, "m/s")]
    names = [s[0] for s in spec]
    swept = r.sample(names, r.randint(1, 2))
    vals, fuzzed = _fuzz(r, spec, 2)
    grid, fixed = {}, {}
    for name, good, unit in spec:
        v = vals[name]
        if name in swept:
            if name in fuzzed:
                grid[name] = v if r.random() < 0.5 else [good, v]
            else:
                grid[name] = [good, 1.1 * good]
        else:
            fixed[name] = v
    kind = r.choice(("grid", "samples"))
    if kind == "samples":
        grid = {k: (v if isinstance(v, list) and len(v) == 2 else v) for k, v in grid.items()}
        if len(grid) == 2:
            grid = {k: (v if isinstance(v, list) else [v, v]) for k, v in grid.items()}
    opts = {}
    if r.random() < 0.3:
        opts["chunk_size"] = r.choice([1, 2, 0, -1, 2.5, True, "4", None, np.int64(3), 1 << 18])
    if r.random() < 0.1:
        opts["separation"] = r.choice(["overlap", "x", None])
    if r.random() < 0.05:
        opts["engine"] = r.choice(["numpy", "gpu", None, 3])
    params = dict(kind=kind, spec=grid, fixed=fixed, **opts)

    def call():
        res = vi.sweep(vi.StandardSolid, **{kind: grid}, fixed=fixed, **opts)
        return res

    def check(res):
        for k in sys.modules["viscoimpact.sweep"].OUTPUTS:
            if k == "rebound":
                continue
            _no_nan(k, res[k])
        if not np.all(np.isfinite(_arr(res["max_force"]))):
            raise AssertionError("max_force not finite")
    return Input("sweep", params, fuzzed, call, check)


def gen_monte_carlo(r):
    k0, m, w0, eta = _good_models(r)
    dist_kind = r.choice(("normal", "uniform", "lognormal", "samples"))
    if dist_kind == "normal":
        spec = [("a", k0, "N/m"), ("b", 0.05 * k0, "N/m")]
    elif dist_kind == "uniform":
        spec = [("a", 0.9 * k0, "N/m"), ("b", 1.1 * k0, "N/m")]
    elif dist_kind == "lognormal":
        spec = [("a", k0, "N/m"), ("b", 0.1, "")]
    else:
        spec = [("a", k0, "N/m")]
    spec += [("m", m, "kg"), ("tau", 1.0 / w0, "s")]
    vals, fuzzed = _fuzz(r, spec, 2)
    if dist_kind == "samples":
        a = vals["a"]
        dist = a if r.random() < 0.3 else [k0, 1.2 * k0, a]
    else:
        dist = (dist_kind, vals["a"], vals["b"])
    n = 8 if r.random() < 0.85 else r.choice([0, 1, -3, 2.5, True, "5", None, np.int64(6)])
    pct = (2.5, 50.0, 97.5) if r.random() < 0.85 else r.choice(
        [(), (150.0,), ("50",), (math.nan,), [50], 50, None])
    seed = 7 if r.random() < 0.9 else r.choice([-1, 2.5, "x", None, np.int64(3)])
    params = dict(distributions={"k0": dist}, n=n, m=vals["m"], tau=vals["tau"],
                  percentiles=pct, seed=seed)

    def call():
        mc = vi.monte_carlo(vi.StandardSolid, {"k0": dist}, n=n, seed=seed, percentiles=pct,
                            fixed=dict(kinf=0.3 * k0, tau=vals["tau"], m=vals["m"], v0=1.0))
        return mc, mc.summary()

    def check(out):
        mc, summ = out
        _no_nan("max_force", mc["max_force"])
        for q, row in summ.items():
            if row.get("n", 1) == 0:
                continue                 # no finite sample: statistics of nothing
            for kk, v in row.items():
                _no_nan(f"summary {q}.{kk}", v)
    return Input(f"monte_carlo.{dist_kind}", params, fuzzed, call, check)


def _formula_entries():
    """Closed forms of viscoimpact.formulas: (name, function, [(param, good, unit)])."""
    ex, asy, grav, sls = vi.exact, vi.asymptotics, vi.drop_weight, vi.standard_solid
    out = []
    for mod, names, spec in [
        (ex, [n for n in dir(ex) if n.startswith("kelvin_voigt_")], [("eta", 0.3, "")]),
        (ex, [n for n in dir(ex) if n.startswith("maxwell_")], [("zeta", 0.3, "")]),
        (asy, ["kelvin_voigt_perturbation", "kelvin_voigt_perturbation_parameters"],
         [("eta", 0.3, ""), ("rho", 0.2, "")]),
        (asy, ["maxwell_perturbation", "maxwell_perturbation_parameters"],
         [("zeta", 0.3, ""), ("rho", 0.2, "")]),
        (asy, ["kelvin_voigt_gravity"], [("eta", 0.3, ""), ("eps0", 0.1, "")]),
        (asy, ["maxwell_gravity", "maxwell_gravity_printed"], [("zeta", 0.3, ""), ("eps0", 0.1, "")]),
        (grav, ["kelvin_voigt_drop_displacement", "kelvin_voigt_drop_velocity",
                "kelvin_voigt_drop_force"], [("tau", 1.0, ""), ("eta", 0.3, ""), ("eps0", 0.1, "")]),
        (grav, ["maxwell_drop_displacement", "maxwell_drop_velocity", "maxwell_drop_force"],
         [("tau", 1.0, ""), ("zeta", 0.3, ""), ("eps0", 0.1, "")]),
        (sls, ["standard_solid_discriminant", "standard_solid_roots"],
         [("Lambda", 0.5, ""), ("rho", 0.3, "")]),
        (sls, ["standard_solid_displacement"], [("tau", 1.0, ""), ("Lambda", 0.5, ""),
                                                ("rho", 0.3, "")]),
    ]:
        for n in names:
            fn = getattr(mod, n, None)
            if callable(fn):
                out.append((f"{mod.__name__.rsplit('.', 1)[-1]}.{n}", fn, spec))
    return out


FORMULAS = _formula_entries()


def gen_formula(r):
    name, fn, spec = r.choice(FORMULAS)
    vals, fuzzed = _fuzz(r, spec, len(spec))

    def check(out):
        items = out.values() if isinstance(out, dict) else (
            out if isinstance(out, (tuple, list)) else [out])
        for i, a in enumerate(items):
            try:
                arr = np.asarray(a)
            except Exception:
                continue
            if arr.dtype.kind in "fc":
                if np.isnan(arr).any():
                    raise AssertionError(f"output {i} is NaN")
    return Input(f"formula.{name}", vals, fuzzed, lambda: fn(*vals.values()), check)


ENTRIES = {"model": gen_model, "methods": gen_model_methods, "from_forms": gen_from_forms,
           "impact": gen_impact, "drop_test": gen_drop_test, "critical": gen_critical,
           "v0_from_drop_height": gen_v0_from_drop_height, "sweep": gen_sweep,
           "monte_carlo": gen_monte_carlo, "formula": gen_formula, "far_rates": gen_far_rates}
#: relative frequency of each entry in a mixed run (cost-weighted)
WEIGHTS = {"model": 3, "methods": 2, "from_forms": 1, "impact": 6, "drop_test": 1,
           "critical": 1, "v0_from_drop_height": 1, "sweep": 1, "monte_carlo": 1, "formula": 3,
           "far_rates": 2}


# ---------------------------------------------------------------------------
# the contract
# ---------------------------------------------------------------------------
class Hang(BaseException):
    pass


def _alarm(signum, frame):
    raise Hang()


def _names_a_parameter(msg, inp):
    names = set()
    for k in inp.params:
        names.add(k)
        names.update(ALIASES.get(k, ()))
    names.update(("model", "m", "v0", "h0", "g", "t", "k", "b", "tau", "k0", "kinf", "separation",
                  "grid", "samples", "fixed", "chunk_size", "engine", "n", "seed",
                  "percentiles", "distributions", "max_bounces", "min_velocity"))
    for nm in names:
        if re.search(rf"(?<![A-Za-z0-9_]){re.escape(nm)}(?![A-Za-z0-9_])", msg):
            return True
    return False


#: the wall-time bound of an input is this many times ``hang`` (which bounds its
#: CPU time: on a loaded machine under ``nice`` an input's wall time is many
#: times its CPU time); a call that blocks without using the CPU is caught by it
HANG_WALL_FACTOR = 5


def run_one(inp, hang):
    """None if the contract holds, else the reason (a string)."""
    watchdog = hang and hasattr(signal, "setitimer")
    if watchdog:
        previous = (signal.signal(signal.SIGALRM, _alarm), signal.signal(signal.SIGPROF, _alarm))
        signal.setitimer(signal.ITIMER_PROF, hang)
        signal.alarm(hang * HANG_WALL_FACTOR)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            try:
                out = inp.thunk()
            except (ValueError, TypeError) as exc:
                msg = str(exc)
                if not msg.strip():
                    return f"{type(exc).__name__} with an empty message"
                if "\n" in msg.strip():
                    return f"{type(exc).__name__} message of several lines: {msg[:200]!r}"
                if not _names_a_parameter(msg, inp):
                    return f"{type(exc).__name__} naming no parameter: {msg[:300]}"
                return None
            except Hang:
                raise
            except Warning as w:
                return f"warning escaped: {type(w).__name__}: {w} | " + _where(w)
            except Exception as exc:
                return f"{type(exc).__name__}: {str(exc)[:300]} | " + _where(exc)
            try:
                inp.check(out)
            except AssertionError as exc:
                return f"bad result: {exc}"
            except Warning as w:
                return f"warning escaped (in the result): {type(w).__name__}: {w} | " + _where(w)
            except Exception as exc:
                return f"result check raised {type(exc).__name__}: {str(exc)[:200]} | " + _where(exc)
        return None
    except Hang:
        return f"hang: no answer within {hang} s of CPU time or {hang * HANG_WALL_FACTOR} s"
    finally:
        if watchdog:
            signal.setitimer(signal.ITIMER_PROF, 0)
            signal.alarm(0)
            signal.signal(signal.SIGALRM, previous[0])
            signal.signal(signal.SIGPROF, previous[1])


def _where(exc):
    tb = traceback.extract_tb(exc.__traceback__)
    tb = [f for f in tb if "viscoimpact" in f.filename] or tb
    return ", ".join(f"{f.filename.rsplit('/', 2)[-1]}:{f.lineno}" for f in tb[-2:])


_WARM = False


def warm_up():
    """One valid call of each path before the timed inputs: the compiled kernels
    (numba, ``viscoimpact[fast]``) are compiled on their first call, once a
    process (> 60 s under load: inputs 0, 1 and 15 of a run were 'hangs')."""
    global _WARM
    if _WARM:
        return
    _WARM = True
    kw = dict(m=0.1, v0=1.0)
    for model in (vi.KelvinVoigt(1e5, 10.0), vi.Maxwell(1e5, 30.0),
                  vi.StandardSolid(1e5, 1e4, 1e-3), vi.Prony(1e4, [2e4, 3e4], [1e-3, 2e-2])):
        for g, sep in ((0.0, "force"), (G, "force"), (0.0, "overlap")):
            vi.impact(model, g=g, separation=sep, **kw).energy
    vi.drop_test(vi.StandardSolid(1e5, 1e4, 1e-3), 0.1, 0.05, max_bounces=2)
    vi.critical_velocity(vi.StandardSolid(1e5, 1e4, 1e-3), 0.1)


def fuzz(n, seed, entry="all", hang=60, progress=60.0, out=sys.stderr, max_report=10000):
    """Run ``n`` inputs; returns the list of (index, entry, reason, call)."""
    warm_up()
    r = random.Random(seed)
    np.random.seed(seed % (2 ** 32))
    names = list(ENTRIES) if entry == "all" else [entry]
    weights = [WEIGHTS[e] for e in names]
    problems = []
    t0 = last = time.monotonic()
    for i in range(n):
        e = r.choices(names, weights)[0]
        try:
            inp = ENTRIES[e](r)
        except Exception as exc:          # a bug of the harness itself
            reason = f"harness: {type(exc).__name__}: {exc} | " + _where(exc)
            problems.append((i, e, reason, ""))
            if len(problems) <= max_report:
                print(f"PROBLEM {len(problems)} (input {i}, {e}): {reason}", file=out, flush=True)
            continue
        reason = run_one(inp, hang)
        if reason is not None:
            problems.append((i, inp.entry, reason, inp.describe()))
            if len(problems) <= max_report:
                print(f"PROBLEM {len(problems)} (input {i}, {inp.entry}): {reason}\n"
                      f"    {inp.describe()}", file=out, flush=True)
        now = time.monotonic()
        if progress and now - last > progress:
            last = now
            print(f"... {i + 1}/{n} inputs, {len(problems)} problems, {now - t0:.0f} s",
                  file=out, flush=True)
    return problems


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--entry", default="all", choices=["all"] + list(ENTRIES))
    ap.add_argument("--hang", type=int, default=60, help="seconds before an input is a hang")
    ap.add_argument("--progress", type=float, default=60.0)
    ap.add_argument("--list", action="store_true")
    a = ap.parse_args(argv)
    if a.list:
        print("\n".join(ENTRIES))
        return 0
    t0 = time.monotonic()
    problems = fuzz(a.n, a.seed, a.entry, a.hang, a.progress)
    dt = time.monotonic() - t0
    print(f"{a.n} inputs (entry {a.entry}, seed {a.seed}), {len(problems)} problems, "
          f"{dt:.0f} s")
    groups = {}
    for _, e, why, _ in problems:             # by entry and the code that failed
        where = why.rsplit(" | ", 1)[-1] if " | " in why else why.split(":")[0]
        groups.setdefault((e, where), 0)
        groups[(e, where)] += 1
    for (e, where), cnt in sorted(groups.items(), key=lambda kv: -kv[1]):
        print(f"  {cnt:6d}  {e}  {where}")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
