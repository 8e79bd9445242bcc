"""``viscoimpact simulate MODEL``: one impact of a rigid mass on a linear
viscoelastic layer, as a table, JSON, a CSV and an image of the time history.

::

    viscoimpact simulate standard-solid --m 0.1 --h0 0.05 --k0 3e6 --kinf 3e5 --tau 3.5e-4

* the models and their options are described once, in :data:`MODELS`, so
  that every command that needs a model reuses the same options, units and
  help (:func:`add_impact_options` adds the impact options);
* every physical value goes through :func:`._common.quantity` (plain
  numbers in SI units, or quantities with units);
* ``--plot FILE`` / ``--csv FILE`` write the time history (PNG/SVG with
  matplotlib, imported lazily; CSV in SI units), both or neither
  (:class:`viscoimpact._files.PendingOutputs`).
"""

from __future__ import annotations

import argparse
import json
import math
import os
from dataclasses import dataclass

import numpy as np

from ..impact import STANDARD_GRAVITY, impact
from ..models.linear import KelvinVoigt, Maxwell, Prony, StandardSolid
from .._files import PendingOutputs
from ._common import (PROG, MissingDependency, add_verbose, arg, json_value, num, output_file,
                      say, write_error)

__all__ = ["MODELS", "EXAMPLE_IMPACT", "add_parser", "add_impact_options", "run"]

# ---------------------------------------------------------------------------
# models


@dataclass(frozen=True)
class Param:
    """One model parameter on the command line (option ``--<name>``)."""
    name: str            # option name and keyword of the model class
    unit: str            # SI unit of the value
    help: str            # meaning, with the paper's symbol
    many: bool = False   # one value per Maxwell branch (nargs="+")
    default: float | None = None   # None: required


@dataclass(frozen=True)
class ModelSpec:
    """A model as the command line knows it."""
    name: str
    cls: type
    title: str
    equations: str
    params: tuple
    example: str
    units_example: str = ""     # the same example with unit strings

    def build(self, values):
        """The model from ``values`` (a mapping of parameter name to float or
        list of floats)."""
        return self.cls(**{p.name: values[p.name] for p in self.params})


EXAMPLE_IMPACT = "--m 0.1 --h0 0.05"

MODELS = {
    "kelvin-voigt": ModelSpec(
        "kelvin-voigt", KelvinVoigt, "Kelvin-Voigt (spring and dashpot in parallel)",
        "F = k x + b dx/dt, Eq. (1.0)",
        (Param("k", "N/m", "spring stiffness k"),
         Param("b", "N s/m", "dashpot coefficient b")),
        "--k 2e6 --b 100", "--k '2 MN/m' --b '100 N*s/m'"),
    "maxwell": ModelSpec(
        "maxwell", Maxwell, "Maxwell (spring and dashpot in series)",
        "dF/dt / k + F / b = dx/dt, Eq. (2.1)",
        (Param("k", "N/m", "spring stiffness k"),
         Param("b", "N s/m", "dashpot coefficient b (relaxation time tau_R = b/k)")),
        "--k 3e6 --b 1500", "--k '3 MN/m' --b '1.5 kN*s/m'"),
    "standard-solid": ModelSpec(
        "standard-solid", StandardSolid, "standard linear solid (Zener)",
        "k(t) = kinf + (k0 - kinf) exp(-t/tau_R), Eq. (3.1)-(3.6)",
        (Param("k0", "N/m", "instantaneous stiffness k0"),
         Param("kinf", "N/m", "long-term stiffness k_inf, 0 < kinf < k0"),
         Param("tau", "s", "relaxation time tau_R")),
        "--k0 3e6 --kinf 3e5 --tau 3.5e-4", "--k0 '3 MN/m' --kinf '0.3 MN/m' --tau '0.35 ms'"),
    "prony": ModelSpec(
        "prony", Prony, "generalised Maxwell (Prony series) with optional parallel dashpot",
        "k(t) = kinf + b delta(t) + sum_i k_i exp(-t/tau_i), Eq. (7.1)",
        (Param("kinf", "N/m", "equilibrium stiffness k_inf (>= 0)"),
         Param("k", "N/m", "branch stiffnesses k_1 k_2 ... (one per Maxwell branch)", many=True),
         Param("tau", "s", "branch relaxation times tau_1 tau_2 ... (same count as --k)",
               many=True),
         Param("b", "N s/m", "parallel dashpot b (default 0)", default=0.0)),
        "--kinf 3e5 --k 1.5e6 1.2e6 --tau 1e-4 1e-3",
        "--kinf '0.3 MN/m' --k '1.5 MN/m' '1.2 MN/m' --tau '0.1 ms' '1 ms'"),
}


def _model_values(spec, args):
    return {p.name: getattr(args, p.name) for p in spec.params}


# ---------------------------------------------------------------------------
# options


def add_impact_options(parser):
    """Options shared by every ``simulate <model>`` parser (and, later, by
    every command that runs an impact)."""
    g = parser.add_argument_group("impact (a number in SI units, or a quantity with units)")
    g.add_argument("--m", type=arg("m", "kg"), required=True, metavar="M",
                   help="impactor mass [kg], e.g. 0.1 or '100 g'")
    v = g.add_mutually_exclusive_group(required=True)
    v.add_argument("--v0", type=arg("v0", "m/s"), metavar="V",
                   help="impact velocity [m/s], e.g. 1 or '1 m/s' (a free collision: g = 0 "
                        "unless --g)")
    v.add_argument("--h0", type=arg("h0", "m"), metavar="H",
                   help="drop height [m], e.g. 0.05 or '50 mm'; v0 = sqrt(2 g h0) (a drop "
                        f"test: g = {STANDARD_GRAVITY} unless --g)")
    g.add_argument("--g", type=arg("g", "m/s^2"), default=None, metavar="G",
                   help=f"gravity acting on the impactor during contact [m/s^2]; default "
                        f"{STANDARD_GRAVITY} with --h0 (drop test), 0 with --v0 (free "
                        f"collision)")
    g.add_argument("--separation", choices=("force", "overlap"), default="force",
                   help="contact ends when the force returns to zero ('force', the "
                        "paper's definition, default) or when the penetration does "
                        "('overlap')")
    _add_output_options(parser)


def _add_output_options(parser):
    o = parser.add_argument_group("output")
    o.add_argument("--json", action="store_true",
                   help="print one JSON object (SI units; null for an infinite value) "
                        "instead of the table")
    o.add_argument("--plot", type=output_file("--plot", (".png", ".svg")), metavar="FILE",
                   help="also write the time history x(t), dx/dt, F(t) over the contact as "
                        "a PNG or SVG image (by the suffix; needs viscoimpact[plot])")
    o.add_argument("--csv", type=output_file("--csv"), metavar="FILE",
                   help="also write the time history as CSV: t [s], x [m], v [m/s], F [N]")
    o.add_argument("--points", type=_points, default=401, metavar="N",
                   help="number of equally spaced times from 0 to t_c for --plot and --csv "
                        f"(default 401, at most {MAX_POINTS:,})")
    add_verbose(o)


#: the most points of --plot/--csv: a CSV of ~85 MB written in ~10 s (the
#: history is smooth: the default 401 points resolve it for any plot, and a
#: million is far beyond what a table of it needs); without a bound, 10**12
#: ran out of memory and 10**8 ran for minutes
MAX_POINTS = 1_000_000


def _points(text):
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"N must be a whole number, got "
                                         f"{_short(text)}") from None
    if not 2 <= n <= MAX_POINTS:
        raise argparse.ArgumentTypeError(
            f"N must be between 2 and {MAX_POINTS:,} (the time history is smooth; "
            f"more points only make the files larger), got {_short(n)}")
    return n


def _short(value, limit=40):
    """``value`` for an error message: at most ``limit`` characters of it."""
    text = str(value)
    if len(text) <= limit:
        return repr(value) if isinstance(value, str) else text
    return f"{text[:limit]!r}... ({len(text)} characters)" if isinstance(value, str) else \
        f"{text[:limit]}... ({len(text)} digits)"


_SIMULATE_NOTES = f"""\
gravity:
  --h0 H   a drop test: v0 = sqrt(2 g h0) and, unless --g says otherwise,
           standard gravity g = {STANDARD_GRAVITY} m/s^2 acts during contact
           (Sections 7-8 of the paper).
  --v0 V   a free collision: g = 0 unless --g is given (Sections 2-6).
  The table states which g was used and why.

units:
  Every physical option takes a plain number in SI units (--m 0.1) or a
  quantity with units, converted with pint (the units extra):
  --m '100 g' --h0 '25 mm' --k0 '2 MN/m' --tau '0.35 ms' --b '20 N*s/m'.
  A unit of the wrong kind is an error: --m '25 mm' -> "expected a mass".

output:
  default  an aligned table: the inputs (with derived parameters such as the
           damping ratio) and the six impact characteristics in ms, mm, N.
  --json   one JSON object on stdout with the keys duration [s], restitution
           [-], max_displacement [m], time_of_max_displacement [s], max_force
           [N], time_of_max_force [s], rebound [bool] and inputs (model,
           parameters, m, v0, h0, g, separation, derived), all in SI units.
           JSON has no infinity: an infinite value is null (the duration and
           the time of maximum displacement when the impactor never separates,
           the maximum displacement under endless creep).
  --plot F the time history over the contact as a PNG or SVG image.
  --csv F  the time history as CSV (t_s, x_m, v_m_per_s, F_N), --points rows.

errors:
  Invalid input prints one line 'viscoimpact: error: ...' naming the
  parameter and exits with status 2 (--verbose adds the traceback)."""


def _model_epilog(spec):
    lines = ["example (100 g impactor dropped from 50 mm, gravity acting):"]
    lines.append(f"  {PROG} simulate {spec.name} {EXAMPLE_IMPACT} {spec.example}")
    lines.append(f"  {PROG} simulate {spec.name} {EXAMPLE_IMPACT} {spec.example} --json")
    if spec.units_example:
        lines += ["", "the same with units, plus an image and a CSV of the time history:",
                  f"  {PROG} simulate {spec.name} --m '100 g' --h0 '50 mm' "
                  f"{spec.units_example} --plot history.png --csv history.csv"]
    lines += ["", _SIMULATE_NOTES]
    return "\n".join(lines)


def add_parser(subparsers):
    """Add ``simulate`` (one sub-parser per model) to the sub-commands of
    ``viscoimpact``."""
    sim = subparsers.add_parser(
        "simulate", help="impact characteristics of one drop test or collision",
        description="Impact of a rigid mass on a linear viscoelastic layer: contact "
                    "duration,\nrestitution, peak displacement and force and their times.",
        epilog="example:\n  " + f"{PROG} simulate standard-solid {EXAMPLE_IMPACT} "
               + MODELS["standard-solid"].example
               + "\n\nsee 'viscoimpact simulate MODEL --help' for the options of a model",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    models = sim.add_subparsers(dest="model", metavar="MODEL", required=True,
                                title="models")
    for spec in MODELS.values():
        mp = models.add_parser(
            spec.name, help=spec.title,
            description=f"Impact of a rigid mass on a linear viscoelastic layer.\n\n"
                        f"model: {spec.title}\n  {spec.equations} of Argatov (2013)",
            epilog=_model_epilog(spec), formatter_class=argparse.RawDescriptionHelpFormatter)
        add_impact_options(mp)
        grp = mp.add_argument_group(f"{spec.name} parameters (SI number or quantity with "
                                    f"units)")
        for p in spec.params:
            kw = dict(type=arg(p.name, p.unit), metavar=p.name.upper(),
                      help=f"{p.help} [{p.unit}]")
            if p.many:
                kw.update(nargs="+", metavar=p.name.upper() + "_i")
            if p.default is None:
                kw["required"] = True
            else:
                kw["default"] = p.default
            grp.add_argument(f"--{p.name}", **kw)
        mp.set_defaults(func=run, spec=spec)
    return sim


# ---------------------------------------------------------------------------
# running


def _run_simulate(args):
    """Build the model, choose g, run the impact; return (result, inputs, g_note)."""
    spec = args.spec
    values = _model_values(spec, args)
    model = spec.build(values)
    if args.g is not None:
        g, g_note = args.g, "from --g"
    elif args.h0 is not None:
        g, g_note = STANDARD_GRAVITY, "default for --h0 (a drop test)"
    else:
        g, g_note = 0.0, ("default for --v0 (a free collision; "
                          f"--g {STANDARD_GRAVITY} for a drop test)")
    if args.h0 is not None:
        res = impact(model, args.m, h0=args.h0, g=g, separation=args.separation)
    else:
        res = impact(model, args.m, args.v0, g=g, separation=args.separation)
    v0 = float(res.v0)
    inputs = {
        "model": spec.name,
        "parameters": values,
        "m": args.m,
        "v0": v0,
        "h0": args.h0,
        "g": g,
        "separation": args.separation,
        "derived": None,
    }
    _check_result(res, inputs)
    inputs["derived"] = _derived(model, args.m, v0, g, inputs)
    return res, inputs, g_note


#: results that may be infinite, and only without rebound (a documented limit:
#: no separation, endless creep, a supremum approached as t -> inf)
_INF_WITHOUT_REBOUND = ("duration", "max_displacement", "time_of_max_displacement",
                        "time_of_max_force")


def _range_error(what, value, inputs):
    vals = [f"{p}={_g(v)}" for p, v in inputs["parameters"].items()]
    vals += [f"{p}={_g(inputs[p])}" for p in ("m", "h0", "v0", "g") if inputs[p] is not None]
    return ValueError(f"{what} is {value} for {', '.join(vals)}: it leaves the double-precision "
                      f"range (|x| <= 1.8e308); rescale the inputs, e.g. use other units")


def _g(v):
    return " ".join(f"{float(x):.6g}" for x in v) if isinstance(v, list) else f"{float(v):.6g}"


def _check_result(res, inputs):
    """A ValueError unless every characteristic is finite, or infinite only
    where :data:`_INF_WITHOUT_REBOUND` allows it: finite input never prints
    ``inf`` or ``nan`` (``null`` in JSON) as a result (the library raises
    for arithmetic that leaves the double range; this is the command line's
    own guard, for every model)."""
    rebound = bool(res.rebound)
    for key, label, sym, _ in _RESULTS:
        v = float(getattr(res, key))
        if math.isnan(v) or (math.isinf(v) and (rebound or key not in _INF_WITHOUT_REBOUND)):
            raise _range_error(f"the {label} {sym}", v, inputs)


def _derived(model, m, v0, g, inputs):
    """Dimensionless groups of the paper for the table and the JSON inputs
    (a ValueError for one that leaves the double range, e.g. epsilon0 at
    v0 = 5e-324 m/s)."""
    d = {}
    with np.errstate(all="ignore"):
        if isinstance(model, (KelvinVoigt, Maxwell)):
            w0 = float(model.omega0(m))
            d["omega0"] = w0
            if isinstance(model, KelvinVoigt):
                d["eta"] = float(model.eta(m))
            else:
                d["zeta"] = float(model.zeta(m))
                d["tau_R"] = float(model.tau)
            if g > 0:
                d["epsilon0"] = _quotient(g, w0 * v0)
        elif isinstance(model, StandardSolid):
            d["rho"] = float(model.rho)
            d["Lambda"] = float(model.Lambda(m))
        else:
            d["k0"] = float(model.instantaneous_stiffness)
    for key, val in d.items():
        if not math.isfinite(val):
            raise _range_error(f"the derived {key} ({_DERIVED_INFO[key][1]})", val, inputs)
    return d


def _quotient(a, b):
    try:
        return float(a) / float(b)
    except ZeroDivisionError:
        return math.inf


_DERIVED_INFO = {
    "omega0": ("rad/s", "undamped angular frequency sqrt(k/m), Eq. (1.6)/(2.6)"),
    "eta": ("-", "damping ratio (loss factor) b/(2 sqrt(k m)), Eq. (1.10b)"),
    "zeta": ("-", "damping ratio (loss factor) sqrt(k m)/(2 b), Eq. (2.6)"),
    "tau_R": ("s", "relaxation time b/k"),
    "epsilon0": ("-", "gravity parameter g/(omega0 v0), Sec. 7"),
    "rho": ("-", "stiffness ratio kinf/k0, Eq. (3.7)"),
    "Lambda": ("-", "k0 tau_R^2/m, Eq. (3.12)"),
    "k0": ("N/m", "instantaneous stiffness kinf + sum k_i"),
}

_PARAM_NOTES = {"m": "impactor mass", "h0": "drop height", "v0": "impact velocity"}

# (key, description, symbol, SI unit -> (display unit, factor))
_RESULTS = (
    ("duration", "contact duration", "t_c", ("ms", 1e3)),
    ("restitution", "coefficient of restitution", "e*", ("", 1.0)),
    ("max_displacement", "maximum displacement", "x_m", ("mm", 1e3)),
    ("time_of_max_displacement", "time of max displacement", "t_m", ("ms", 1e3)),
    ("max_force", "maximum force", "F_M", ("N", 1.0)),
    ("time_of_max_force", "time of max force", "t_M", ("ms", 1e3)),
)


_DISPLAY = {"s": ("ms", 1e3), "m": ("mm", 1e3)}


def _show(value, unit):
    """Engineering display of an SI value (or a list of them): seconds as ms,
    metres as mm, or in SI units where that would overflow (h0 = 1e308 m)."""
    vals = value if isinstance(value, list) else [value]
    shown, factor = _DISPLAY.get(unit, (unit, 1.0))
    if not all(math.isfinite(v * factor) for v in vals if math.isfinite(v)):
        shown, factor = unit, 1.0
    return " ".join(num(v * factor, 6) for v in vals), shown


def _table(res, inputs, g_note, spec):
    rows = []       # (label, value, unit, note)
    for p in spec.params:
        val, unit = _show(inputs["parameters"][p.name], p.unit)
        rows.append((p.name, val, unit, p.help))
    rows.append(("m", *_show(inputs["m"], "kg"), _PARAM_NOTES["m"]))
    if inputs["h0"] is not None:
        rows.append(("h0", *_show(inputs["h0"], "m"), _PARAM_NOTES["h0"]))
        rows.append(("v0", num(inputs["v0"], 6), "m/s", "impact velocity sqrt(2 g h0)"))
    else:
        rows.append(("v0", num(inputs["v0"], 6), "m/s", _PARAM_NOTES["v0"]))
    rows.append(("g", num(inputs["g"], 6), "m/s^2", f"gravity during contact, {g_note}"))
    sep_note = ("contact ends when the force returns to zero" if inputs["separation"] == "force"
                else "contact ends when the penetration returns to zero")
    rows.append(("separation", inputs["separation"], "", sep_note))
    for key, val in inputs["derived"].items():
        unit, note = _DERIVED_INFO[key]
        val, unit = _show(val, "" if unit == "-" else unit)
        rows.append((key, val, unit, note))

    out = [f"{PROG} simulate {spec.name}: {spec.title}", f"  {spec.equations}", "", "inputs"]
    w = [max(len(r[i]) for r in rows) for i in range(3)]
    for label, val, unit, note in rows:
        out.append(f"  {label:<{w[0]}}  {val:>{w[1]}} {unit:<{w[2]}}  {note}".rstrip())

    out += ["", "results"]
    rrows = []
    si = {"ms": "s", "mm": "m"}
    for key, label, sym, (unit, factor) in _RESULTS:
        v = float(getattr(res, key))
        if math.isfinite(v) and not math.isfinite(v * factor):   # t_c of 1e306 s
            unit, factor = si[unit], 1.0
        rrows.append((label, sym, num(v * factor), unit if math.isfinite(v) else ""))
    w = [max(len(r[i]) for r in rrows) for i in range(3)]
    for label, sym, val, unit in rrows:
        out.append(f"  {label:<{w[0]}}  {sym:<{w[1]}}  {val:>{w[2]}} {unit}".rstrip())
    if bool(res.rebound):
        reb = "yes (the impactor leaves the layer at t_c)"
    else:
        reb = "no rebound (plastic impact: the impactor stays on the layer; t_c = inf, e* = 0)"
    out.append(f"  {'rebound':<{w[0]}}  {'':<{w[1]}}  {reb}")
    return "\n".join(out)


def _write_history(res, args, outputs):
    """--csv and --plot: the time history over the contact, written to
    temporaries of ``outputs`` (renamed into place when the command succeeds)."""
    from ..report import plotting
    t = plotting.time_grid(res, args.points)
    with np.errstate(all="ignore"):
        h = plotting.history(res, t)
    for key, what in (("x", "displacement"), ("v", "velocity"), ("F", "force")):
        bad = ~np.isfinite(h[key])
        if bad.any():
            i = int(np.argmax(bad))
            raise ValueError(f"the time history cannot be written: the {what} at t = "
                             f"{float(t[i]):.6g} s is {float(h[key][i])} (it leaves the "
                             f"double-precision range); rescale the inputs, e.g. use other "
                             f"units")
    done = []
    if args.csv:
        import csv
        try:
            with outputs.open(args.csv, "--csv", newline="") as fh:
                w = csv.writer(fh)
                w.writerow(["t_s", "x_m", "v_m_per_s", "F_N"])
                for row in zip(h["t"], h["x"], h["v"], h["F"]):
                    w.writerow([repr(float(v)) for v in row])
        except OSError as exc:
            raise write_error("--csv", args.csv, exc) from None
        done.append(f"{PROG}: wrote {args.csv} ({t.size} rows: t_s, x_m, v_m_per_s, F_N)")
    if args.plot:
        try:
            from matplotlib.figure import Figure
        except ImportError as exc:
            raise MissingDependency(ImportError(
                "--plot needs matplotlib, which is not installed; install the plot extra: "
                "pip install 'viscoimpact[plot]'")) from exc
        fig = Figure(figsize=(6.4, 6.4), layout="constrained")
        axes = fig.subplots(3, 1, sharex=True)
        plotting.plot_history(res, t, ax=list(axes), units="si")
        spec = args.spec
        fig.suptitle(f"{spec.name}: t_c = {num(float(res.duration) * 1e3)} ms, "
                     f"e* = {num(float(res.restitution))}, "
                     f"F_M = {num(float(res.max_force))} N", fontsize="medium")
        for ax in axes:
            ax.grid(alpha=0.3)
        fmt = args.plot.rsplit(".", 1)[-1].lower()
        try:
            fig.savefig(outputs.path(args.plot, "--plot"), format=fmt, dpi=120)
        except OSError as exc:
            raise write_error("--plot", args.plot, exc) from None
        done.append(f"{PROG}: wrote {args.plot} (time history)")
    return done


def run(args, stdout):
    """``viscoimpact simulate MODEL ...``: print the table (or JSON), write the
    files; return the exit status."""
    res, inputs, g_note = _run_simulate(args)
    if args.csv and args.plot and os.path.abspath(args.csv) == os.path.abspath(args.plot):
        raise ValueError(f"--csv and --plot name the same file {args.csv!r}")
    done = []
    # both files or neither: written to temporaries, renamed into place at the end
    with PendingOutputs() as outputs:
        if args.csv or args.plot:
            done = _write_history(res, args, outputs)
        if args.json:
            obj = res.to_dict()
            obj["inputs"] = inputs
            text = json.dumps(json_value(obj), indent=2, allow_nan=False)
        else:
            text = _table(res, inputs, g_note, args.spec)
    for line in done:
        say(line)
    print(text, file=stdout)
    return 0


