"""Fuzzing of every file and command-line input of viscoimpact.

Entry points:

* ``units``     -- the quantity parser behind every physical CLI option
                   (``viscoimpact.cli._common.quantity``): random and mutated unit strings;
* ``simulate``  -- ``viscoimpact simulate ...`` through ``cli.main(argv)``: valid
                   command lines mutated option by option (values, units,
                   missing/duplicated/unknown options, output files);
* ``trace``     -- ``viscoimpact analyze FILE.csv ...``: random and mutated trace
                   CSV files (missing columns, NaN, non-monotonic time, garbage);
* ``analyze``   -- every option of ``analyze`` (columns, units, polarity,
                   detection levels, specimen, ``--csv`` output paths incl.
                   the input file, folders, devices, missing folders) on valid
                   force and acceleration traces, now and then a mutated one;
* ``fit``       -- ``viscoimpact fit FILE... ``: models, velocities/heights per
                   file, ``--fit-on``, ``--linearity``, ``--alpha`` and the
                   trace options, on valid and mutated traces (real fits);
* ``reproduce`` -- ``viscoimpact reproduce``: ``--out`` folders (new, nested,
                   a file, unwritable, empty, NUL, too long), ``--format``,
                   flags; a stale report in the folder; disk-full errors
                   injected at random file writes.  The figure computations
                   are replaced by one tiny figure (a real run takes ~30 s);
                   option parsing, folder handling, every file write and the
                   report are the real code;
* ``extremes``, ``specials``, ``signals`` (in ``fuzz_edges.py``) -- every
                   numeric option at the edges of double precision; devices,
                   FIFOs, folders, sockets and links to them as inputs and
                   outputs; SIGINT/SIGTERM/SIGHUP at random moments of real
                   (forked) commands.

For each input the harness checks the contract of issue 8: the exit status
is 0 or 2 (1 = "internal error" is a finding); on 2, stderr is exactly one
line ``viscoimpact: error: ...``; nothing ever prints a traceback; JSON output
parses and has no NaN; a failing command creates or changes no file in its
folder; no temporary (``*.part``) is ever left; a failing ``reproduce``
leaves no ``index.html``/``manifest.json`` (the marks of a complete report).

Usage::

    python3 fuzz/fuzz_inputs.py --entry all --n 100000 --seed 1

Progress goes to stderr every minute (``--progress SECONDS``), each problem
as it is found.  The CI suite runs a seeded slice of a few hundred inputs per
entry point (``tests/cli/test_fuzz.py``).  Run it from a scratch folder: the
harness works in a temporary folder of its own.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import math
import os
import random
import signal
import sys
import tempfile
import time

import numpy as np

from viscoimpact import cli
from viscoimpact.cli._common import quantity

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import fuzz_jobs  # noqa: E402

NUMBERS = ["0", "-0", "1", "-1", "1e-300", "1e300", "1e400", "-1e400", "nan", "NaN", "inf",
           "-inf", "Infinity", "0x10", "1_000", "1,5", "١", "1e", "e3", ".", "-", "+",
           "   2.5  ", "", " ", "\t", "1/0", "2**1024", "3.14159", "1e-320", "0.0001",
           "100000", "0.1", "0.05", "3e6", "3e5", "3.5e-4", "20", "1e5", "9.81"]
UNITS = ["g", "kg", "mg", "lb", "mm", "m", "cm", "um", "in", "ms", "s", "us", "N/m",
         "MN/m", "kN/mm", "N*s/m", "N s/m", "kg/s", "m/s", "km/h", "m/s**2", "g0", "Pa",
         "MPa", "degC", "dimensionless", "", "kg*m", "1/s", "meter", "newton / meter",
         "foo", "m/", "**", "(", "N/m)", "m^2", "%", "rad", "J"]
JUNK = ["abc", "--", "-m", "==", "None", "True", "[]", "{}", "1 2", "1e3 mm mm",
        "😀", "\x00", "'", '"', "\\", "a" * 300, "1" * 400, "-1e-3", "1 / 0 m"]


def rnd_token(r):
    k = r.random()
    if k < 0.45:
        return r.choice(NUMBERS)
    if k < 0.8:
        return f"{r.choice(NUMBERS)} {r.choice(UNITS)}".strip()
    if k < 0.9:
        return r.choice(NUMBERS) + r.choice(UNITS)
    return r.choice(JUNK)


# ---------------------------------------------------------------------------
_PARSER = None


def _cached_parser():
    """The CLI's own parser, built once (argparse parsers are reusable):
    building it is most of the cost of a short command."""
    global _PARSER
    if _PARSER is None:
        _PARSER = _build_parser()
    return _PARSER


_build_parser = cli.build_parser


class Hang(BaseException):
    """One input ran longer than ``HANG_SECONDS`` (a BaseException, so that no
    ``except Exception`` of the code under test swallows it)."""


#: an input that runs longer than this is reported as a hang (0: no watchdog)
HANG_SECONDS = 120
#: ... of CPU time of this process (ITIMER_PROF: on a loaded machine, under
#: ``nice``, a 1e6-row ``--points`` CSV took > 120 s of wall time); and this
#: many times as many seconds of wall time, for a call that blocks without
#: using the CPU (30: a process under ``nice -n 19`` among others' jobs got
#: ~2 % of a core, and a valid first command exceeded 5 x 120 s of wall time)
HANG_WALL_FACTOR = 30


def _alarm(signum, frame):
    raise Hang()


def run_main(argv):
    out, err = io.StringIO(), io.StringIO()
    cli.build_parser = _cached_parser          # only for the duration of this call
    watchdog = HANG_SECONDS and hasattr(signal, "setitimer")
    if watchdog:
        previous = (signal.signal(signal.SIGALRM, _alarm), signal.signal(signal.SIGPROF, _alarm))
        signal.setitimer(signal.ITIMER_PROF, HANG_SECONDS)
        signal.alarm(HANG_SECONDS * HANG_WALL_FACTOR)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = cli.main(argv)
            except SystemExit as exc:  # pragma: no cover - main must not exit
                code = ("SystemExit", exc.code)
            except Hang:
                code = ("hang", f"no result after {HANG_SECONDS} s of CPU time or "
                                f"{HANG_SECONDS * HANG_WALL_FACTOR} s")
    finally:
        if watchdog:
            signal.setitimer(signal.ITIMER_PROF, 0)
            signal.alarm(0)
            signal.signal(signal.SIGALRM, previous[0])
            signal.signal(signal.SIGPROF, previous[1])
        cli.build_parser = _build_parser
    if code in (129, 130, 143) and err.getvalue().endswith("viscoimpact: interrupted\n"):
        # a signal sent to this process (the command runs in it and reports it as
        # interrupted): it is meant for the harness, which stops
        raise KeyboardInterrupt(f"the fuzzer was interrupted (exit status {code})")
    return code, out.getvalue(), err.getvalue()


def snapshot(folder):
    """{relative path: (size, mtime_ns)} of every file under ``folder``."""
    snap = {}
    for root, _, files in os.walk(folder):
        for f in files:
            fp = os.path.join(root, f)
            try:
                st = os.stat(fp)
            except OSError:
                continue
            snap[os.path.relpath(fp, folder)] = (st.st_size, st.st_mtime_ns)
    return snap


def check_files(code, before, after):
    """No temporary left behind, and a failing command creates or changes no file."""
    parts = [f for f in after if f.endswith(".part")]
    if parts:
        return f"temporary file(s) left behind: {parts[:3]}"
    if code != 0:
        changed = [f for f in after if before.get(f) != after[f]]
        if changed:
            return f"failing command created or changed {changed[:3]}"
    return None


class Progress:
    """Progress on stderr every ``every`` seconds, and each problem as found."""

    every = 60.0
    #: appended to the entry's name (the shard of a ``--jobs`` run)
    tag = ""

    def __init__(self, name, n):
        self.name, self.n, self.t0 = name + Progress.tag, n, time.perf_counter()
        self.last = self.t0

    def record(self, i, problems, what, problem):
        """After input ``i``: ``(what, problem)`` added to ``problems`` if
        ``problem`` is not None, then the progress report."""
        if problem:
            problems.append((what, problem))
        self(i, problems, problems[-1] if problem else None)

    def __call__(self, i, problems, new=None):
        if new is not None and Progress.every:
            what, why = (new if isinstance(new, tuple) and len(new) == 2 else (new, ""))
            print(f"[{self.name}] PROBLEM at input {i}: {str(why)[:1000]} <- "
                  f"{repr(what)[:600]}", file=sys.stderr, flush=True)
        now = time.perf_counter()
        if Progress.every and (now - self.last >= Progress.every or i == self.n):
            self.last = now
            rate = i / max(now - self.t0, 1e-9)
            print(f"[{self.name}] {i}/{self.n} inputs, {len(problems)} problems, "
                  f"{rate:.1f}/s, {now - self.t0:.0f} s", file=sys.stderr, flush=True)


def check_cli(argv, code, out, err, outfiles=()):
    """Return a problem description, or None when the contract holds."""
    if "Traceback" in out or "Traceback" in err:
        return "traceback"
    if code not in (0, 2):
        return f"exit status {code!r}: {err.strip()[:200]}"
    if code == 2:
        lines = err.strip("\n").split("\n")
        if len(lines) != 1 or not lines[0].startswith("viscoimpact: error:"):
            return f"error is not one line: {err[:200]!r}"
        for f in outfiles:
            if os.path.exists(f):
                return f"failing command left {f!r} behind"
    if code == 0 and "--json" in argv and not {"--help", "-h", "--version"} & set(argv):
        def no_constant(name):        # NaN, Infinity, -Infinity are not JSON
            raise ValueError(f"{name} in JSON")
        try:
            json.loads(out, parse_constant=no_constant)
        except json.JSONDecodeError as exc:
            return f"invalid JSON: {exc}"
        except ValueError as exc:     # (a file named "NaN" in a string is fine)
            return str(exc)
    return None


# ---------------------------------------------------------------------------
@contextlib.contextmanager
def _fast_analysis(mc_samples=8):
    """The analyses of a trace (``analyze_trace``, ``analyze_recording``) with
    ``mc_samples`` Monte Carlo realisations of the noise instead of the default
    64 (the fewest they take): the same code on the same values, each loop run
    fewer times.  A valid ``analyze`` costs ~0.8 CPU-s with 64 (90 % of it that
    loop), ~0.15 s with 8: in entries whose subject is the files, the signals or
    the option values, not the propagation of the noise."""
    from viscoimpact.lab import analysis, pipeline
    funcs = [f for f in (analysis.analyze_trace, pipeline.analyze_recording)
             if "mc_samples" in (f.__kwdefaults__ or {})]
    saved = [f.__kwdefaults__["mc_samples"] for f in funcs]
    for f in funcs:
        f.__kwdefaults__["mc_samples"] = mc_samples
    try:
        yield
    finally:
        for f, v in zip(funcs, saved):
            f.__kwdefaults__["mc_samples"] = v


def fuzz_units(n, seed):
    r = random.Random(seed)
    kinds = [("m", "kg"), ("h0", "m"), ("v0", "m/s"), ("k", "N/m"), ("b", "N s/m"),
             ("tau", "s"), ("g", "m/s^2"), ("alpha", "-")]
    problems = []
    prog = Progress("units", n)
    for i in range(1, n + 1):
        text = rnd_token(r)
        name, unit = r.choice(kinds)
        p = None
        try:
            val = quantity(text, name, unit)
        except ValueError as exc:
            msg = str(exc)
            if "\n" in msg.strip() or not msg:
                p = (text, f"multi-line/empty message {msg!r}")
        except Exception as exc:  # noqa: BLE001 - this is what we look for
            p = (text, f"{type(exc).__name__}: {exc}")
        else:
            if not isinstance(val, float) or math.isnan(val):
                p = (text, f"returned {val!r}")
        if p:
            problems.append(p)
        prog(i, problems, p)
    return problems


MODELS = {
    "kelvin-voigt": [("--k", "1e5"), ("--b", "20")],
    "maxwell": [("--k", "1e5"), ("--b", "50")],
    "standard-solid": [("--k0", "3e6"), ("--kinf", "3e5"), ("--tau", "3.5e-4")],
    "prony": [("--kinf", "1e4"), ("--k", "1e5", "2e4"), ("--tau", "1e-4", "3e-3"),
              ("--b", "5")],
}
COMMON = [("--m", "0.1"), ("--h0", "0.05")]
OPTIONAL = [("--g", "9.81"), ("--separation", "force"), ("--separation", "overlap"),
            ("--json",), ("--verbose",)]


def mutate_simulate(r, tmp):
    model = r.choice(list(MODELS))
    opts = [list(o) for o in COMMON + MODELS[model]]
    if r.random() < 0.3:
        opts[1] = ["--v0", "1.0"]
    for o in OPTIONAL:
        if r.random() < 0.2:
            opts.append(list(o))
    outfiles = []
    if r.random() < 0.15:
        f = os.path.join(tmp, f"h{r.randrange(10**9)}.csv")
        opts.append(["--csv", f])
        outfiles.append(f)
    elif r.random() < 0.1:
        opts.append(["--csv", _out_path(r)])            # odd paths, relative to tmp
    if r.random() < 0.03:                               # a real figure (~0.15 s)
        opts.append(["--plot", r.choice(PLOT_PATHS) if r.random() < 0.8 else rnd_token(r)])
    # mutations
    for _ in range(r.choice([0, 1, 1, 2, 3])):
        k = r.random()
        if k < 0.55 and opts:
            o = r.choice(opts)
            if len(o) > 1:
                o[r.randrange(1, len(o))] = rnd_token(r)
        elif k < 0.7 and opts:
            opts.pop(r.randrange(len(opts)))
        elif k < 0.8 and opts:
            opts.append(list(r.choice(opts)))
        elif k < 0.9:
            opts.append([r.choice(["--x", "--K", "-m", "--m0", "--plot", "--out"]),
                         rnd_token(r)])
        else:
            model = r.choice(list(MODELS) + ["kelvin", "voigt", "", "KV"])
    argv = ["simulate", model] + [t for o in opts for t in o]
    argv = [a for a in argv if a != "--verbose"]  # a traceback is allowed with --verbose
    return argv, outfiles


@contextlib.contextmanager
def _in_tempdir():
    """Run in a fresh temporary folder (mutated output paths are relative)."""
    cwd = os.getcwd()
    with tempfile.TemporaryDirectory() as tmp:
        os.chdir(tmp)
        try:
            yield tmp
        finally:
            os.chdir(cwd)


def _clean(tmp, keep):
    """Remove everything under ``tmp`` but the files in ``keep``."""
    for root, dirs, files in os.walk(tmp, topdown=False):
        for f in files:
            fp = os.path.join(root, f)
            if os.path.relpath(fp, tmp) not in keep:
                os.remove(fp)
        for d in dirs:
            dp = os.path.join(root, d)
            if not os.path.islink(dp):
                try:
                    os.rmdir(dp)
                except OSError:
                    pass


def _run_checked(argv, tmp, outfiles=(), keep=()):
    """Run one command line in ``tmp``; return a problem or None."""
    before = snapshot(tmp)
    code, out, err = run_main(argv)
    after = snapshot(tmp)
    p = check_cli(argv, code, out, err, outfiles) or check_files(code, before, after)
    _clean(tmp, set(keep))
    return p


def fuzz_simulate(n, seed):
    r = random.Random(seed)
    problems = []
    prog = Progress("simulate", n)
    with _in_tempdir() as tmp:
        for i in range(1, n + 1):
            argv, outfiles = mutate_simulate(r, tmp)
            p = _run_checked(argv, tmp, outfiles)
            prog.record(i, problems, argv, p)
    return problems


def _good_trace(r):
    fs = 50e3
    t = np.arange(-200, 1500) / fs
    tc = 0.0006
    F = np.where((t > 0) & (t < tc), 400 * np.sin(np.pi * np.clip(t, 0, tc) / tc), 0.0)
    noise = np.random.default_rng(r.randrange(2 ** 32)).normal(0.0, 1.0, t.size)
    F = F + r.gauss(0, 1) * 0.5 + noise
    return t, F


def mutate_trace(r, path):
    t, F = _good_trace(r)
    rows = [list(p) for p in zip(np.char.mod("%.9g", t).tolist(), np.char.mod("%.9g", F).tolist())]
    header = ["t", "F"]
    for _ in range(r.choice([0, 1, 1, 2, 3])):
        if not rows:
            break
        k = r.random()
        i = r.randrange(len(rows))
        if k < 0.15:
            rows[i][r.randrange(len(rows[i]))] = r.choice(["nan", "", "abc", "inf", "1e400", "--"])
        elif k < 0.25:
            rows[i], rows[min(i + 5, len(rows) - 1)] = rows[min(i + 5, len(rows) - 1)], rows[i]
        elif k < 0.35:
            header = [r.choice(["t", "time", "", "F", "force"]), r.choice(["F", "a", "", "x"])]
        elif k < 0.45:
            rows = rows[: r.randrange(0, 8)]
        elif k < 0.55:
            rows[i] = rows[i][:1]
        elif k < 0.65:
            rows = [[row[0], "0"] for row in rows]       # no contact
        elif k < 0.7:
            rows.insert(i, [rnd_token(r), rnd_token(r), rnd_token(r)])
        elif k < 0.75:
            header = []
        elif k < 0.8:
            rows = [row for row in rows if r.random() < 0.5]
        elif k < 0.85:
            rows[i] = rows[i][:1] + [(rows[i][1] if len(rows[i]) > 1 else "") + ";" + rnd_token(r)]
        else:
            rows[i][0] = rows[i - 1][0] if i and rows[i - 1] else rows[i][0]    # repeated time
    sep = r.choice([",", ",", ",", ";", "\t"])
    with open(path, "w", encoding="utf-8", errors="replace") as fh:
        if header:
            fh.write(sep.join(header) + "\n")
        for row in rows:
            fh.write(sep.join(row) + "\n")


def _write_good(path, r, kind="force"):
    t, F = _good_trace(r)
    if kind == "acceleration":       # impactor acceleration [g], positive downwards
        sig = 1.0 - F / (0.1 * 9.80665)
        np.savetxt(path, np.c_[t * 1e3, sig], delimiter=",", header="time_ms,a_g",
                   comments="")
    else:
        np.savetxt(path, np.c_[t, F], delimiter=",", header="t,F", comments="")


def fuzz_trace(n, seed):
    """``viscoimpact analyze FILE.csv``: mutated trace files (with mutated
    impact and specimen options)."""
    r = random.Random(seed)
    problems = []
    prog = Progress("trace", n)
    with _in_tempdir() as tmp:
        path = os.path.join(tmp, "trace.csv")
        for i in range(1, n + 1):
            mutate_trace(r, path)
            argv = ["analyze", path, "--m", r.choice(["0.1", "100 g", rnd_token(r)]),
                    r.choice(["--v0", "--h0"]), r.choice(["0.99", "0.05", rnd_token(r)]),
                    "--radius", r.choice(["2.5e-3", "2.5 mm", rnd_token(r)]),
                    "--thickness", r.choice(["0.5e-3", "0.5 mm", rnd_token(r)])]
            if r.random() < 0.3:
                argv.append("--json")
            p = _run_checked(argv, tmp, keep=["trace.csv"])
            prog.record(i, problems, argv[2:], p)
    return problems


#: output paths (relative to the temporary folder) and what is there
OUT_PATHS = ["out.csv", "sub/out.csv", "nodir/out.csv", "", " ", "a\x00b.csv", "x" * 300 + ".csv",
             "/proc/version/x.csv", "sub", "sub/", ".", "..", "-", "--json", "good.csv",
             "./good.csv", "accel.csv", "o\nut.csv", "😀.csv", "out.png", "/dev/full",
             "/proc/self/status", "good.csv/x.csv"]


PLOT_PATHS = ["h.png", "h.svg", "H.PNG", "nodir/h.png", "h.pdf", "h", "", " ", "a\x00.png",
              "/dev/null", "h.csv", ".png", "x" * 300 + ".svg", "/proc/version/h.png",
              "o\nut.svg"]


def _out_path(r):
    return r.choice(OUT_PATHS) if r.random() < 0.7 else rnd_token(r)


TRACE_OPTIONS = {
    "--g": lambda r: r.choice(["0", "9.81", "9.80665", "1 g0", rnd_token(r)]),
    "--time-col": lambda r: r.choice(["0", "t", "time_ms", "1", "2", "-1", "x", "", rnd_token(r)]),
    "--force-col": lambda r: r.choice(["1", "F", "0", "2", "-1", "a_g", "", rnd_token(r)]),
    "--accel-col": lambda r: r.choice(["1", "a_g", "F", "3", "", rnd_token(r)]),
    "--time-unit": lambda r: r.choice(["s", "ms", "us", "ns", "min", "m", "", "kg", rnd_token(r)]),
    "--signal-unit": lambda r: r.choice(["N", "kN", "mN", "lbf", "g", "m/s^2", "mm/s^2",
                                         "ft/s^2", "s", "", rnd_token(r)]),
    "--polarity": lambda r: r.choice(["1", "-1", "0", "2", "+1", rnd_token(r)]),
    "--baseline": lambda r: r.choice(["10", "50", "150", "199", "1000", "5000", "9", "0",
                                      rnd_token(r)]),
    "--threshold": lambda r: r.choice(["5", "3", "0.5", "0", "1e6", rnd_token(r)]),
    "--release": lambda r: r.choice(["2", "1", "0", "10", "1e6", rnd_token(r)]),
}
ANALYZE_OPTIONS = {
    "--radius": lambda r: r.choice(["2.5e-3", "2.5 mm", "0", rnd_token(r)]),
    "--thickness": lambda r: r.choice(["0.5e-3", "0.5 mm", "1e-9", rnd_token(r)]),
    "--sigma-ref": lambda r: r.choice(["1e7", "10 MPa", "1e12", "0", rnd_token(r)]),
    "--smooth": lambda r: r.choice(["5", "7", "4", "3", "101", "100001", rnd_token(r)]),
    "--csv": _out_path,
}


def _trace_opts(r, kind, table):
    opts = []
    if kind == "acceleration":
        opts += [["--accel-col", "a_g"], ["--signal-unit", "g"], ["--time-unit", "ms"],
                 ["--time-col", "time_ms"]]
    for name, gen in table.items():
        if r.random() < 0.12:
            opts.append([name, gen(r)])
    return opts


def _mutate_opts(r, opts, table):
    for _ in range(r.choice([0, 1, 1, 2, 3])):
        k = r.random()
        if k < 0.5 and opts:
            o = r.choice(opts)
            if len(o) > 1:
                o[1] = rnd_token(r) if r.random() < 0.5 else table.get(o[0], rnd_token)(r)
        elif k < 0.65 and opts:
            opts.pop(r.randrange(len(opts)))
        elif k < 0.75 and opts:
            opts.append(list(r.choice(opts)))
        elif k < 0.9:
            name = r.choice(list(table))
            opts.append([name, table[name](r)])
        else:
            opts.append([r.choice(["--x", "--csv", "--plot", "--out", "-m", "--force",
                                   "--verbose=1"]), rnd_token(r)])
    return opts


def _setup_traces(tmp, r):
    _write_good(os.path.join(tmp, "good.csv"), r)
    _write_good(os.path.join(tmp, "accel.csv"), r, "acceleration")
    os.makedirs(os.path.join(tmp, "sub"), exist_ok=True)
    with open(os.path.join(tmp, "sub", "keep.txt"), "w") as fh:
        fh.write("keeps sub/ a folder\n")
    return ["good.csv", "accel.csv", os.path.join("sub", "keep.txt")]


def fuzz_analyze(n, seed):
    """``viscoimpact analyze``: every option (columns, units, detection,
    specimen, --csv output paths) mutated on valid force and acceleration
    traces, with a mutated trace now and then."""
    r = random.Random(seed)
    problems = []
    prog = Progress("analyze", n)
    with _in_tempdir() as tmp:
        keep = _setup_traces(tmp, r)
        for i in range(1, n + 1):
            kind = "acceleration" if r.random() < 0.3 else "force"
            f = "accel.csv" if kind == "acceleration" else "good.csv"
            if r.random() < 0.1:
                mutate_trace(r, os.path.join(tmp, "bad.csv"))
                f = "bad.csv"
            opts = [["--m", "0.1"], [r.choice(["--v0", "--h0"]), r.choice(["0.99", "0.05"])]]
            opts += _trace_opts(r, kind, {**TRACE_OPTIONS, **ANALYZE_OPTIONS})
            if r.random() < 0.3:
                opts.append(["--json"])
            opts = _mutate_opts(r, opts, {**TRACE_OPTIONS, **ANALYZE_OPTIONS})
            argv = ["analyze", f] + [t for o in opts for t in o]
            argv = [a for a in argv if a != "--verbose"]
            p = _run_checked(argv, tmp, keep=keep)
            prog.record(i, problems, argv[1:], p)
    return problems


FIT_MODELS = ["kelvin-voigt", "maxwell", "standard-solid", "hertz", "hunt-crossley", "KV", "",
              "prony", "x", "Kelvin_Voigt", "qlv", "power-law-damped",
              "nonlinear-kelvin-voigt"]
FIT_OPTIONS = {
    "--model": lambda r: r.choice(FIT_MODELS),
    "--fit-on": lambda r: r.choice(["force", "displacement", "both", "x", ""]),
    "--separation": lambda r: r.choice(["force", "overlap", "x"]),
    "--alpha": lambda r: r.choice(["0.05", "0", "1", "0.5", "2", rnd_token(r)]),
    "--h0": lambda r: " ".join(r.choice(["0.05", "0.025", rnd_token(r)])
                               for _ in range(r.choice([1, 1, 2, 3]))),
    "--v0": lambda r: " ".join(r.choice(["1.0", "0.7", rnd_token(r)])
                               for _ in range(r.choice([1, 1, 2, 3]))),
    "--timeout": lambda r: r.choice(["20", "5", "1e-9", "0", "-1", "20 s", "0.2 min",
                                     "20 kg", rnd_token(r)]),
}


def _fuzz_lab():
    """fuzz_lab.py (the fit options of issue 16 and the rig inputs live there)."""
    if sys.modules.get(__name__) is not None:
        sys.modules.setdefault("fuzz_inputs", sys.modules[__name__])
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import fuzz_lab
    return fuzz_lab


#: the share of fit inputs with the options of issue 16, and of those with --rig
P_FIT16, P_RIG = 0.6, 0.2


def fuzz_fit(n, seed):
    """``viscoimpact fit FILE... --m --v0|--h0 --model ... [--fit-on] [--linearity] [--json]``
    on valid synthetic traces, mutated trace files and mutated options
    (all the trace options of ``analyze`` too); in 60 % of the inputs also
    1-3 of the options of issue 16 (``--model auto`` or a list, ``--fix``,
    ``--bounds``, ``--start`` with and without units, ``--criterion``, ``--ringing``,
    ``--g0-candidates``, ``--window``, ``--interval`` with small ``--n-boot`` /
    ``--steps``, ``--covariance``, ``--level``, ``--seed``, ``--plot``,
    ``--report``; ``--rig`` with a raw LVM recording, ``--filter``,
    ``--bounce``) at valid and invalid values (``fuzz_lab.fit16_options``)."""
    r = random.Random(seed)
    problems = []
    prog = Progress("fit", n)
    table = {**TRACE_OPTIONS, **FIT_OPTIONS}
    lab = _fuzz_lab()
    with _in_tempdir() as tmp, _fast_analysis(8):
        keep = _setup_traces(tmp, r) + lab.fit_setup(tmp)
        for i in range(1, n + 1):
            new = r.random() < P_FIT16
            rig = new and r.random() < P_RIG
            kind = "acceleration" if r.random() < 0.15 and not rig else "force"
            good = "accel.csv" if kind == "acceleration" else "good.csv"
            files = [good]
            if rig:
                files = ["drop.lvm"] + (["drop.lvm"] if r.random() < 0.1 else [])
            elif r.random() < (0.1 if new else 0.3):
                mutate_trace(r, os.path.join(tmp, "bad.csv"))
                files = ["bad.csv"] if r.random() < 0.5 else [good, "bad.csv"]
            elif r.random() < 0.2:
                files = [good, good]
            model = r.choice(FIT_MODELS[:3]) if r.random() < 0.85 else r.choice(FIT_MODELS)
            opts = [["--m", "0.1"], ["--v0", " ".join(["1.0"] * len(files))],
                    ["--model", model]]
            if rig:
                opts = [o for o in opts if o[0] == "--model" or r.random() < 0.4]
                opts.append(["--rig", "rig.toml" if r.random() < 0.95 else "missing.toml"])
            # with the options of issue 16 the rest of the line is mostly valid (or
            # nearly every one of them is refused for another option's error)
            if r.random() < 0.2:
                opts.append(["--fit-on", r.choice(["force", "displacement", "both"]) if new
                             else FIT_OPTIONS["--fit-on"](r)])
            if r.random() < 0.2 and (not new or len(files) > 1):
                opts.append(["--linearity"])
            if r.random() < 0.3:
                opts.append(["--json"])
            if not rig and (not new or r.random() < 0.2):
                opts += _trace_opts(r, kind, TRACE_OPTIONS)
            if new:
                lab.fit16_options(r, opts, rig)
            if not new or r.random() < 0.3:   # (the new options: mostly valid lines)
                opts = _mutate_opts(r, opts, table)
            argv = ["fit", *files]
            for o in opts:
                argv.append(o[0])
                if len(o) > 1:
                    argv += o[1].split(" ") if o[0] in ("--v0", "--h0") else o[1:]
            # argparse keeps the last --timeout (mutated ones before it are still
            # parsed and checked): every fit stops after 20 s (and as long
            # for its intervals), below HANG_SECONDS
            argv += ["--timeout", "20"]
            argv = [a for a in argv if a != "--verbose"]
            p = _run_checked(argv, tmp, keep=keep)
            prog.record(i, problems, argv[1:], p)
    return problems


# ---------------------------------------------------------------------------
# reproduce: the real command (option parsing, folder handling, every file
# write, the report) with the figure computations replaced by one tiny figure,
# and disk-full failures injected at random writes
class _DiskFull:
    p = 0.0
    r = random.Random(0)


@contextlib.contextmanager
def _fast_reproduce():
    from viscoimpact import _files
    from viscoimpact.report import reproduce as R

    def tiny():
        x = np.linspace(0.0, 1.0, 5)
        def draw(fig, tables):       # an empty figure: matplotlib's drawing is not
            pass                     # under test, and was 90 % of the time per input
        return R.FigureSpec("tiny", "tiny", "a tiny figure", {"data": {"x": x, "y": x ** 2},
                            "extra": {"x": x}}, draw, figsize=(1.0, 1.0))

    real_mkstemp = _files.tempfile.mkstemp

    def mkstemp(*a, **k):
        if _DiskFull.r.random() < _DiskFull.p:
            raise OSError(28, "No space left on device")
        return real_mkstemp(*a, **k)

    class _Tempfile:           # the module _files sees, with a failing mkstemp
        def __getattr__(self, name):
            return mkstemp if name == "mkstemp" else getattr(tempfile, name)

    saved = (R._BUILDERS, R.errata_rows, R.table1_data, R._start_table1, _files.tempfile,
             R.table1_figure)
    R._BUILDERS = (tiny,)
    rows = R.errata_rows()[:2]
    R.errata_rows = lambda: rows
    R.table1_data = lambda: None
    R._start_table1 = lambda: None
    R.table1_figure = (lambda real: (lambda data: (None, "skipped by the fuzzer")
                                     if data is None else real(data)))(R.table1_figure)
    _files.tempfile = _Tempfile()
    try:
        yield
    finally:
        (R._BUILDERS, R.errata_rows, R.table1_data, R._start_table1, _files.tempfile,
         R.table1_figure) = saved


REPRO_OUT = ["rep", "rep/a/b", "sub", "sub/", ".", "", " ", "a\x00b", "x" * 300,
             "good.csv", "good.csv/x", "/proc/version/x", "/proc/self/status", "-",
             "--format", "re\np", "😀", "rep/../rep2"]
REPRO_OPTIONS = {
    "--out": lambda r: r.choice(REPRO_OUT) if r.random() < 0.8 else rnd_token(r),
    "--format": lambda r: " ".join(r.choice(["png", "svg", "pdf", "", "PNG", "jpg"])
                                   for _ in range(r.choice([1, 1, 2, 3]))),
}


def fuzz_reproduce(n, seed):
    """``viscoimpact reproduce --out DIR [--format ...] [--skip-table1]
    [--no-progress]``: mutated options and output folders, a stale report in
    the folder, and disk-full errors injected at random file writes; a
    failing run must leave no index.html/manifest.json behind."""
    r = random.Random(seed)
    _DiskFull.r = random.Random(seed + 1)
    problems = []
    prog = Progress("reproduce", n)
    with _in_tempdir() as tmp, _fast_reproduce():
        keep = _setup_traces(tmp, r)
        for i in range(1, n + 1):
            opts = [["--out", REPRO_OPTIONS["--out"](r)]]
            if r.random() < 0.3:
                opts.append(["--format", REPRO_OPTIONS["--format"](r)])
            for flag in ("--skip-table1", "--no-progress"):
                if r.random() < 0.3:
                    opts.append([flag])
            opts = _mutate_opts(r, opts, REPRO_OPTIONS)
            argv = ["reproduce"]
            for o in opts:
                argv.append(o[0])
                if len(o) > 1:
                    argv += o[1].split(" ") if o[0] == "--format" else o[1:]
            argv = [a for a in argv if a != "--verbose"]
            outs = [argv[j + 1] for j in range(1, len(argv) - 1) if argv[j] == "--out"]
            out = outs[-1] if outs else None          # argparse keeps the last
            stale = False
            if out and r.random() < 0.3 and "\x00" not in out:
                try:                       # an earlier, complete report in the folder
                    os.makedirs(out, exist_ok=True)
                    with open(os.path.join(out, "index.html"), "w") as fh:
                        fh.write("<html>an earlier report</html>")
                    stale = True
                except (OSError, ValueError):
                    pass
            _DiskFull.p = 0.2 if r.random() < 0.3 else 0.0
            before = snapshot(tmp)
            code, sout, serr = run_main(argv)
            _DiskFull.p = 0.0
            after = snapshot(tmp)
            p = check_cli(argv, code, sout, serr)
            if p is None:
                parts = [f for f in after if f.endswith(".part")]
                if parts:
                    p = f"temporary file(s) left behind: {parts[:3]}"
            if p is None and code != 0 and out and "\x00" not in out:
                p = _check_no_report(tmp, out, before, after, stale)
            if p is None and code == 0:
                f = os.path.join(out, "index.html") if out else None
                if not (f and os.path.isfile(f) and "earlier report" not in open(f).read()):
                    p = "successful run wrote no new index.html"
            _clean(tmp, set(keep))
            prog.record(i, problems, argv[1:], p)
    return problems


def _check_no_report(tmp, out, before, after, stale):
    """After a failing run: no index.html/manifest.json in ``out``, unless the
    run did not touch the folder at all and the one there is the earlier,
    complete report."""
    try:
        rel = os.path.relpath(os.path.abspath(out), tmp)
    except ValueError:
        return None
    if rel.startswith(".."):
        return None                           # outside the temporary folder
    inside = (lambda f: rel == "." or f == rel or f.startswith(rel + os.sep))
    touched = any(before.get(f) != after.get(f) for f in set(before) | set(after)
                  if inside(f))
    for marker in ("index.html", "manifest.json"):
        f = os.path.join(out, marker)
        if os.path.isfile(f) and (touched or not stale or marker != "index.html"):
            return f"failing run left {f!r} (looks like a complete report)"
    return None


ENTRIES = {"units": fuzz_units, "simulate": fuzz_simulate, "trace": fuzz_trace,
           "analyze": fuzz_analyze, "fit": fuzz_fit, "reproduce": fuzz_reproduce}
#: the entries of fuzz_edges.py, imported when one of them runs
EDGE_ENTRIES = ("extremes", "specials", "signals")


def entry(name):
    """The function of entry point ``name`` (of this file or of fuzz_edges.py)."""
    if name in ENTRIES:
        return ENTRIES[name]
    # fuzz_edges imports this module by name: the same module object when this
    # file runs as the script
    if sys.modules.get(__name__) is not None:
        sys.modules.setdefault("fuzz_inputs", sys.modules[__name__])
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import fuzz_edges
    return fuzz_edges.ENTRIES[name]


def warm_up():
    """Each model's ``simulate`` once, with and without gravity, before the timed
    inputs (no watchdog): the compiled kernels (numba, ``viscoimpact[fast]``)
    are compiled on their first call, once a process."""
    global HANG_SECONDS
    saved, HANG_SECONDS = HANG_SECONDS, 0
    try:
        for model, opts in MODELS.items():
            for extra in ([], ["--g", "9.81"], ["--v0", "1", "--separation", "overlap"]):
                argv = ["simulate", model, "--m", "0.1"]
                argv += ([] if "--v0" in extra else ["--h0", "0.05"])
                run_main(argv + [t for o in opts for t in o] + extra + ["--json"])
    finally:
        HANG_SECONDS = saved


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--entry", default="all", choices=["all", *ENTRIES, *EDGE_ENTRIES])
    ap.add_argument("--n", type=int, default=100_000, help="inputs (of all the shards)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json", help="write a summary here")
    ap.add_argument("--progress", type=float, default=60.0, metavar="SECONDS",
                    help="report progress on stderr every SECONDS (0: never)")
    ap.add_argument("--jobs", type=int, default=1, metavar="J",
                    help="run J processes (shards), each with its share of --n and its "
                         "own seed, 1000 * SEED + I for shard I; counts summed")
    ap.add_argument("--shard", type=fuzz_jobs.parse_shard, metavar="I/J",
                    help="run only shard I of J (what --jobs J runs in its process I)")
    a = ap.parse_args(argv)
    if a.jobs < 1:
        ap.error(f"--jobs must be >= 1, got {a.jobs}")
    if a.jobs > 1:
        if a.shard:
            ap.error("--jobs and --shard exclude each other")
        return fuzz_jobs.run_jobs(a, os.path.abspath(__file__))
    Progress.every = a.progress
    n, seed = a.n, a.seed
    if a.shard:
        i, j = a.shard
        n, seed = fuzz_jobs.shard_inputs(a.n, i, j), fuzz_jobs.shard_seed(a.seed, i, j)
        Progress.tag = f"#{i}/{j}"
    if a.entry != "units":               # (the only entry that runs no command)
        warm_up()
    summary = {}
    for name in ([*ENTRIES, *EDGE_ENTRIES] if a.entry == "all" else [a.entry]):
        # CPU time of this process and of its children (the forked commands of
        # the signals entry)
        t0, c0 = time.perf_counter(), sum(os.times()[:4])
        probs = entry(name)(n, seed)
        dt, cpu = time.perf_counter() - t0, sum(os.times()[:4]) - c0
        summary[name] = fuzz_jobs.summarise(n, seed, probs, dt, cpu)
        print(f"{name:9s} {n} inputs (seed {seed}{Progress.tag and ', shard ' + Progress.tag[1:]}"
              f") in {dt:.0f} s, {cpu:.0f} CPU-s: {len(probs)} problems", flush=True)
        for p in probs[:10]:
            print("   ", str(p[-1])[:300], "<-", repr(p[0])[:300])
        if a.json:
            with open(a.json, "w") as fh:
                json.dump(summary, fh, indent=1)
    return 0 if all(v["problems"] == 0 for v in summary.values()) else 1

if __name__ == "__main__":
    sys.exit(main())
