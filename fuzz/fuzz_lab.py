"""Fuzzing of ``viscoimpact analyze FILE... --rig RIG.toml``: rig files and the rig-mode options.

Each input is a rig file -- the acceptance test's, mutated: values replaced
by random tokens and quantities of the wrong dimension, keys dropped,
unknown keys added, tables made scalars, the TOML broken byte-wise, a BOM,
bytes that are not UTF-8, an empty file, a missing one, a folder -- and a
command line of the rig mode with mutated options (``--m``, ``--h0``,
``--v0``, ``--diameter``, ``--thickness``, the columns, sensitivities and
polarities, ``--bounce``, ``--window``, ``--filter``, ``--group``,
``--segment``, ``--plausibility``, ``--csv``, ``--plot``, ``--report``,
``--json``) on a short synthetic LVM recording (and now and then two files,
one of them broken).

The contract (the harness of fuzz/fuzz_inputs.py): exit status 0 or 2 (with
several files also 1, and then the one line saying how many failed); on 2,
stderr is exactly one line ``viscoimpact: error: ...``; never a traceback;
JSON output parses and has no NaN; a failing command creates or changes no
file and leaves no ``*.part`` temporary.

Usage::

    python3 fuzz/fuzz_lab.py --n 2000 --seed 1

A seeded slice runs in the test suite (tests/cli/test_analyze_lab.py).
"""

from __future__ import annotations

import argparse
import os
import random
import sys
import tomllib
from pathlib import Path

_HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(_HERE))
sys.path.insert(0, str(_HERE.parent / "tests" / "lab"))

import fuzz_inputs as fi  # noqa: E402
from lab_scenarios import RIG_TOML, scenario, write  # noqa: E402

BASE = tomllib.loads(RIG_TOML)
QUANTITIES = ["358.39 g", "0.35839", "0.225 mV/N", "1.023 mV/g", "8.5 mm", "0.563 mm", "5 kHz",
              "1 kg", "3 mm", "1e400", "-1", "0", "nan", "1 mV/kg", "2 pC/N", "10 mV/pC", "auto",
              "-1 mV/N", "1 V/(m/s^2)", "ms", "us", "CFC1000", "lowpass 5 kHz", "1e-300 g"]
KEYS = ["mass", "gravity", "time_unit", "specimen", "channels", "drop", "filter", "baseline",
        "name", "notes", "massa", "units", "source"]


def _toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v) if v == v and abs(v) != float("inf") else ("nan" if v != v else "inf")
    return '"' + str(v).replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


def dumps(d, prefix=""):
    """A minimal TOML writer for the rig dicts (tables, strings, numbers, booleans)."""
    lines, tables = [], []
    for k, v in d.items():
        if isinstance(v, dict):
            tables.append((k, v))
        else:
            lines.append(f"{k} = {_toml_value(v) if not isinstance(v, list) else str(v)}")
    out = "\n".join(lines)
    for k, v in tables:
        name = f"{prefix}{k}"
        sub = dumps(v, name + ".")
        if any(not isinstance(x, dict) for x in v.values()) or not v:
            out += f"\n[{name}]\n"
        out += "\n" + sub
    return out + "\n"


def _leaves(d, path=()):
    for k, v in d.items():
        if isinstance(v, dict):
            yield from _leaves(v, path + (k,))
        else:
            yield path + (k,)


def mutate_rig(r):
    """Bytes of a mutated rig file (or None for 'no file')."""
    import copy
    d = copy.deepcopy(BASE)
    for _ in range(r.choice([0, 1, 1, 2, 3])):
        leaves = list(_leaves(d))
        k = r.random()
        if k < 0.45 and leaves:
            path = r.choice(leaves)
            node = d
            for p in path[:-1]:
                node = node[p]
            node[path[-1]] = r.choice([r.choice(QUANTITIES), fi.rnd_token(r), r.random() * 10 - 2,
                                       r.choice([True, False, 1, -1, 0, 2])])
        elif k < 0.6 and leaves:
            path = r.choice(leaves)
            node = d
            for p in path[:-1]:
                node = node[p]
            node.pop(path[-1], None)
        elif k < 0.75:
            tab = r.choice([d, d.get("channels", {}), d.get("specimen", {})])
            if isinstance(tab, dict):
                tab[r.choice(KEYS + ["sensitivty", "colum", "polarity", "offset", "pre_impact",
                                     "coupling", "height", "velocity"])] = r.choice(QUANTITIES)
        elif k < 0.85:
            key = r.choice(list(d))
            d[key] = r.choice(QUANTITIES)
        else:
            tab = d.setdefault(r.choice(["drop", "filter", "baseline"]), {})
            if isinstance(tab, dict):      # an earlier mutation may have made it a value
                tab[r.choice(["height", "velocity", "force", "lowpass", "order", "window",
                              "threshold", "guard", "height_uncertainty"])] = r.choice(
                    QUANTITIES + [3, 0, 13, -2])
    text = dumps(d)
    data = text.encode()
    k = r.random()
    if k < 0.05:
        data = b"\xef\xbb\xbf" + data
    elif k < 0.1 and data:
        i = r.randrange(len(data))
        data = data[:i] + bytes([r.randrange(256)]) + data[i + 1:]
    elif k < 0.12:
        data = b""
    elif k < 0.14:
        data = data.replace(b"=", b"", 1)
    elif k < 0.15:
        data = "mass = \"358 g\"\n".encode("utf-16")
    return data


OPTIONS = {
    "--m": lambda r: r.choice(["0.35839", "358.39 g", "400 g", fi.rnd_token(r)]),
    "--h0": lambda r: r.choice(["0.03", "30 mm", fi.rnd_token(r)]),
    "--v0": lambda r: r.choice(["0.77", "1", fi.rnd_token(r)]),
    "--h0-sd": lambda r: r.choice(["0.001", "1 mm", fi.rnd_token(r)]),
    "--v0-sd": lambda r: r.choice(["0.001", "0", fi.rnd_token(r)]),
    "--diameter": lambda r: r.choice(["8.5 mm", "0.0085", fi.rnd_token(r)]),
    "--radius": lambda r: r.choice(["4.25 mm", fi.rnd_token(r)]),
    "--thickness": lambda r: r.choice(["0.563 mm", fi.rnd_token(r)]),
    "--force-col": lambda r: r.choice(["Load", "Acceleration", "0", "1", "7", "Kraft", ""]),
    "--accel-col": lambda r: r.choice(["Acceleration", "Load", "2", "x"]),
    "--force-sensitivity": lambda r: r.choice(QUANTITIES + [fi.rnd_token(r)]),
    "--accel-sensitivity": lambda r: r.choice(QUANTITIES + [fi.rnd_token(r)]),
    "--force-polarity": lambda r: r.choice(["1", "-1", "auto", "0", "x"]),
    "--accel-polarity": lambda r: r.choice(["1", "-1", "auto", "2"]),
    "--bounce": lambda r: r.choice(["0", "1", "2", "5", "-1", "x"]),
    "--window": lambda r: [r.choice(["0.01", "0.015", "0", "-1", "nan", fi.rnd_token(r)]),
                           r.choice(["0.03", "0.02", "1e9", "0.01", fi.rnd_token(r)])],
    "--filter": lambda r: r.choice(["CFC1000", "CFC600", "lowpass:5kHz", "lowpass:40kHz",
                                    "none", "force=CFC1000", "pressure=CFC60", "lowpass:-1",
                                    "cfc:0", fi.rnd_token(r)]),
    "--group": lambda r: r.choice(["height", "none", "re:drop_(\\d)", "re:(", "meta:Operator",
                                   "Operator", fi.rnd_token(r)]),
    "--segment": lambda r: r.choice(["0", "1", "all", "-1", "x"]),
    "--plausibility": lambda r: r.choice(["raise", "warn", "maybe"]),
    "--time-unit": lambda r: r.choice(["s", "ms", "kg", fi.rnd_token(r)]),
    "--threshold": lambda r: r.choice(["5", "0", "1e9", fi.rnd_token(r)]),
    "--sigma-ref": lambda r: r.choice(["1e7", "-1", fi.rnd_token(r)]),
    "--csv": lambda r: r.choice(["out.csv", "sub", "", "nofolder/x.csv", "drop.lvm", "rig.toml"]),
    "--plot": lambda r: r.choice(["figs", "drop.lvm", "", "nofolder/figs", "sub/keep.txt"]),
    "--report": lambda r: r.choice(["rep", "drop.lvm", "", "nofolder/rep", "rig.toml"]),
}
SLOW = ("--plot", "--report")


def _setup(tmp):
    rec, tr, model = scenario(1, bounces=2, post=20e-3, pre=15e-3)
    write(rec, os.path.join(tmp, "drop.lvm"), "lvm")
    with open(os.path.join(tmp, "broken.lvm"), "w") as fh:
        fh.write("LabVIEW Measurement\t\r\nnothing\r\n")
    os.makedirs(os.path.join(tmp, "sub"), exist_ok=True)
    with open(os.path.join(tmp, "sub", "keep.txt"), "w") as fh:
        fh.write("keeps sub/ a folder\n")
    return ["drop.lvm", "broken.lvm", os.path.join("sub", "keep.txt")]


def _check(argv, code, out, err, several):
    if several and code == 1:
        lines = err.strip("\n").split("\n")
        if "Traceback" in out + err:
            return "traceback"
        if len(lines) != 1 or "recordings failed" not in lines[0]:
            return f"exit 1 without the one line of failures: {err[:200]!r}"
        return None
    return fi.check_cli(argv, code, out, err)


def fuzz_lab(n, seed):
    """Mutated rig files and rig-mode command lines; returns the problems found."""
    r = random.Random(seed)
    problems = []
    prog = fi.Progress("lab", n)
    with fi._in_tempdir() as tmp:
        keep = _setup(tmp)
        for i in range(1, n + 1):
            rig = "rig.toml"
            k = r.random()
            if k < 0.03:
                rig = "missing.toml"
            elif k < 0.05:
                rig = "sub"
            else:
                data = mutate_rig(r) if r.random() < 0.7 else RIG_TOML.encode()
                with open(os.path.join(tmp, rig), "wb") as fh:
                    fh.write(data)
            files = ["drop.lvm"]
            several = r.random() < 0.1
            if several:
                files.append(r.choice(["broken.lvm", "drop.lvm", "nothing*.lvm"]))
            opts = []
            for opt in r.sample(list(OPTIONS), r.choice([0, 1, 1, 2, 3])):
                if opt in SLOW and r.random() < 0.7:
                    continue
                v = OPTIONS[opt](r)
                opts.append([opt, *(v if isinstance(v, list) else [v])])
            if r.random() < 0.3:
                opts.append(["--json"])
            argv = ["analyze", *files, "--rig", rig] + [t for o in opts for t in o]
            before = fi.snapshot(tmp)
            code, out, err = fi.run_main(argv)
            after = fi.snapshot(tmp)
            p = _check(argv, code, out, err, several)
            if p is None and code == 2:
                p = fi.check_files(code, before, after)
            if p is None:
                parts = [f for f in after if f.endswith(".part")]
                if parts:
                    p = f"temporaries left: {parts[:3]}"
            fi._clean(tmp, set(keep))
            prog.record(i, problems, argv[1:], p)
    return problems


# ---------------------------------------------------------------------------
# the fit options of issue 16, for the ``fit`` entry of fuzz_inputs.py

#: parameter names of every family (identify.FAMILIES), a few that none has
FIT_NAMES = ["k", "b", "k0", "rho", "tau", "K", "n", "c", "C", "p", "A", "g_inf", "x", "",
             "kinf", "B"]
FIT_VALUES = ["20", "1e5", "3e6 N/m", "300 kN/m", "0.35 ms", "3.5e-4", "0.3", "1.5", "2",
              "20 kg", "1 s", "nan", "inf", "-inf", "-1", "0", "1e400", "5e-324", "1e308",
              "20 N s/m", "0.02 kN*s/m", "1e5 N/m^1.5"]
#: models: one, lists (valid, with a duplicate, an unknown or an empty item), auto
FIT_MODEL_LISTS = ["kelvin-voigt,maxwell", "standard-solid,qlv", "hertz,hunt-crossley",
                   "kelvin-voigt, standard-solid", "kelvin-voigt,kelvin-voigt",
                   "kelvin-voigt,", ",", "auto,maxwell", "x,maxwell", "KV,maxwell",
                   "maxwell,standard-solid,kelvin-voigt"]


#: values of each parameter (SI, and with a unit) near the synthetic trace's
GOOD = {"k": ["1e5", "3e5 N/m", "300 kN/m"], "b": ["20", "20 N s/m", "0.02 kN*s/m"],
        "k0": ["3e6", "3 MN/m"], "rho": ["0.1", "0.5"], "tau": ["3.5e-4", "0.35 ms"],
        "K": ["1e7", "1e7 N/m^1.5"], "n": ["1.5", "1"], "c": ["0.5", "0.5 s/m"],
        "C": ["1e3"], "p": ["1"], "A": ["1e7"], "g_inf": ["0.3"]}
RANGES = {"k": ("1e4", "1e7"), "b": ("1", "100"), "tau": ("0.05 ms", "5 ms"),
          "k0": ("1e5", "1e8"), "rho": ("0.01", "0.99"), "n": ("1", "2.5"),
          "K": ("1e5", "1e10"), "c": ("0", "10"), "A": ("1e5", "1e10"), "g_inf": ("0.01", "0.9"),
          "C": ("1", "1e6"), "p": ("0.5", "2")}


def _names(opts):
    """The parameter names of the models of ``opts`` (those of every family when
    the ``--model`` is auto, unknown or has none)."""
    from viscoimpact.identify import FAMILIES, family_of
    text = next((o[1] for o in opts if o[0] == "--model" and len(o) > 1), "")
    names = []
    for item in text.split(","):
        try:
            names += [q.name for q in family_of(item.strip())[0].params]
        except ValueError:
            pass
    return names or sorted({q.name for f in FAMILIES.values() for q in f.params})


def _assign(r, opts):
    names = _names(opts)
    name = r.choice(names) if r.random() < 0.85 else r.choice(FIT_NAMES)
    if r.random() < 0.7:
        value = r.choice(GOOD.get(name, ["1"]))
    else:
        value = r.choice(FIT_VALUES) if r.random() < 0.85 else fi.rnd_token(r)
    if r.random() < 0.92:
        return f"{name}={value}"
    return r.choice([name, f"={value}", f"{name}=", f"{name}=={value}",
                     f" {name} = {value} "])


def _bounds(r, opts):
    names = _names(opts)
    name = r.choice(names) if r.random() < 0.85 else r.choice(FIT_NAMES)
    lo, hi = RANGES.get(name, ("1e-3", "1e3"))
    k = r.random()
    if k < 0.65:
        text = f"{lo}:{hi}"
    elif k < 0.72:
        text = f"{hi}:{lo}"                      # LO > HI
    elif k < 0.77:
        text = f"{lo}:{lo}"
    elif k < 0.88:
        text = r.choice([lo, f":{hi}", f"{lo}:", "a:b", "nan:1", "-inf:inf", "0:1e400",
                         f"{lo}:{hi}:{hi}", ":"])
    else:
        text = f"{r.choice(FIT_VALUES)}:{r.choice(FIT_VALUES)}"
    return f"{name}={text}"


def _pick(r, good, bad, p_good=0.75):
    return r.choice(good) if r.random() < p_good else (r.choice(bad) if r.random() < 0.8
                                                       else fi.rnd_token(r))


#: option -> a generator of its values (a list: several argv items), called
#: with (random, the options so far)
FIT16_OPTIONS = {
    "--model": lambda r, o: r.choice(["auto", "AUTO", " auto "] if r.random() < 0.2
                                     else FIT_MODEL_LISTS),
    "--fix": _assign,
    "--bounds": _bounds,
    "--start": _assign,
    "--criterion": lambda r, o: _pick(r, ["aicc", "bic", "aic", "aicc_ar", "bic_ar"],
                                      ["x", "", "AICC"]),
    "--ringing": lambda r, o: _pick(r, ["auto", "on", "off"], ["x", "", "AUTO", "yes"]),
    "--g0-candidates": None,
    "--window": lambda r, o: _pick(r, [["-0.003", "0.02"], ["-2 ms", "10 ms"],
                                       ["-0.004", "0.03"]],
                                   [["0.02", "0.01"], ["nan", "1"], ["-1", "1e9"],
                                    ["0.0001", "0.0002"], ["0.01", "0.01"], ["-inf", "inf"],
                                    ["1 kg", "2 kg"], ["0", "0.01"]]),
    "--interval": lambda r, o: _pick(r, ["covariance", "profile", "bootstrap", "mcmc",
                                         "bootstrap", "mcmc"], ["x", "", "MCMC"], 0.9),
    "--covariance": lambda r, o: _pick(r, ["ar", "hac", "max"], ["x", ""]),
    "--level": lambda r, o: _pick(r, ["0.95", "0.5", "0.9", "0.683"],
                                  ["0", "1", "1.5", "-0.1", "nan", "95", "0.95 s"]),
    "--n-boot": lambda r, o: _pick(r, ["10", "12"], ["9", "0", "-1", "x", "1e3"], 0.75),
    "--refit": lambda r, o: _pick(r, ["local", "full"], ["x", "", "FULL"], 0.8),
    "--steps": lambda r, o: _pick(r, ["20", "24"], ["19", "0", "x", "1e3"], 0.75),
    "--seed": lambda r, o: _pick(r, ["1", "0", "12345"], ["-1", "x", "1.5"], 0.75),
    "--plot": lambda r, o: _pick(r, ["figs"], ["", "good.csv", "nofolder/figs",
                                               "sub/keep.txt", "sub"], 0.6),
    "--report": lambda r, o: _pick(r, ["rep"], ["", "good.csv", "nofolder/rep", "sub",
                                                "sub/keep.txt"], 0.6),
}
#: options with real cost (a figure per file ~1 s, a report ~0.8 s, auto 8 fits)
FIT16_SLOW = {"--plot": 0.15, "--report": 0.3}
RIG_OPTIONS = {
    "--filter": lambda r, o: OPTIONS["--filter"](r),
    "--bounce": lambda r, o: OPTIONS["--bounce"](r),
    "--window": lambda r, o: r.choice([["0.01", "0.03"], ["0.015", "0.02"], ["0", "1e9"]])
    if r.random() < 0.5 else FIT16_OPTIONS["--window"](r, o),
}


def fit_setup(tmp):
    """A raw LVM recording and its rig file in ``tmp`` (the ``--rig`` inputs of
    the fit entry); the names to keep."""
    rec, _, _ = scenario(2, bounces=2, post=20e-3, pre=15e-3)
    write(rec, os.path.join(tmp, "drop.lvm"), "lvm")
    with open(os.path.join(tmp, "rig.toml"), "w") as fh:
        fh.write(RIG_TOML)
    return ["drop.lvm", "rig.toml"]


def fit16_options(r, opts, rig):
    """Add 1-3 of the options of issue 16 to ``opts`` (lists ``[name, value...]``),
    valid values mostly, and sizes that keep a fit cheap (``--n-boot 10``,
    ``--steps 20`` with their intervals); with ``rig`` the raw-recording options
    too.  A model ``auto`` or a list replaces the ``--model`` of ``opts``."""
    table = dict(FIT16_OPTIONS, **(RIG_OPTIONS if rig else {}))
    names = r.sample(sorted(table), r.choice([1, 1, 2, 3]))
    if "--model" in names:                 # first: the names of --fix etc. follow it
        names.remove("--model")
        names.insert(0, "--model")
    if "--g0-candidates" in names and r.random() < 0.7:   # (it needs several models)
        opts[:] = [o for o in opts if o[0] != "--model"] + [["--model",
                                                            r.choice(FIT_MODEL_LISTS[:3])]]
    for name in names:
        if name in FIT16_SLOW and r.random() > FIT16_SLOW[name]:
            continue
        gen = table[name]
        if gen is None:
            opts.append([name])
            continue
        v = gen(r, opts)
        if name == "--model":
            if v.strip().lower() == "auto" and r.random() < 0.7:
                v = r.choice(FIT_MODEL_LISTS[:3])    # auto: 8 fits; in 30 % of these
            opts[:] = [o for o in opts if o[0] != "--model"]
        opts.append([name, *(v if isinstance(v, list) else [v])])
        method = {"--n-boot": "bootstrap", "--refit": "bootstrap", "--steps": "mcmc",
                  "--seed": r.choice(["bootstrap", "mcmc"])}.get(name)
        if method and not any(o[0] == "--interval" for o in opts) and r.random() < 0.7:
            opts.append(["--interval", method])     # (they apply to that interval only)
        if name == "--interval" and v in ("bootstrap", "mcmc") and r.random() < 0.9:
            opts.append(["--n-boot", "10"] if v == "bootstrap" else ["--steps", "20"])
            if r.random() < 0.5:
                opts.append(["--seed", "1"])
    if ["--refit", "full"] in opts and not any(o[0] == "--n-boot" for o in opts):
        opts.append(["--n-boot", "10"])     # never 200 whole fits (the default)
    if ["--interval", "mcmc"] in opts and not any(o[0] == "--steps" for o in opts):
        # never the default 600 steps, for the cost: such a fit runs into the
        # --timeout of 20 s.  (The stop by --timeout printed emcee's traceback,
        # seed 20261214 of this entry; fixed in f0559b1, tested by
        # tests/identify/test_intervals_mcmc.py::test_mcmc_out_of_time_prints_no_traceback)
        opts.append(["--steps", "20"])
    return opts


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--progress", type=float, default=60.0, metavar="SECONDS")
    a = ap.parse_args(argv)
    fi.Progress.every = a.progress
    probs = fuzz_lab(a.n, a.seed)
    print(f"lab {a.n} inputs (seed {a.seed}): {len(probs)} problems", flush=True)
    for what, why in probs[:10]:
        print("   ", str(why)[:300], "<-", repr(what)[:300])
    return 0 if not probs else 1


if __name__ == "__main__":
    sys.exit(main())
