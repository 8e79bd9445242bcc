"""The edges of the command line that ``fuzz_inputs.py`` missed (issue 14):
extreme numbers, special files and termination signals.

Entry points (run through ``fuzz_inputs.py --entry NAME``, which also lists
them, or this file directly with the same options):

* ``extremes`` -- every numeric option of ``simulate`` (``--points`` too),
  ``analyze`` and ``fit`` at the edges of double precision (±1e308,
  1.8e308, 5e-324, 1e-300, 1e-320, ``10**400`` as text, nan, inf, -0, ...,
  with and without units) on otherwise valid command lines.  Besides the
  contract of ``fuzz_inputs.check_cli``: a ``simulate`` result never shows
  ``inf``/``nan`` (JSON ``null``) where finite input must give a finite
  value (only t_c, t_m, t_M and x_m of an impact without rebound may be
  infinite), and its inputs section never shows one at all;
* ``specials`` -- devices (``/dev/null``, ``/dev/zero``, ``/dev/full``,
  ``/dev/urandom``), FIFOs (with and without a process at the other end),
  folders, a socket, ``/proc`` files, symbolic links to each of them and
  dangling ones, as the input of ``analyze``/``fit`` and as every output
  (``simulate --csv/--plot``, ``analyze --csv``, ``reproduce --out``).
  Besides the contract: nothing blocks (a FIFO output waits
  ``_files.FIFO_WAIT`` for its reader, set to 0.02 s here), and every
  special file is still what it was (a device not replaced by a regular
  file, a link still a link to the same target);
* ``signals`` -- real subprocesses (forked from this one after the imports,
  so an input costs the command, not Python's start-up) running
  ``simulate --csv [--plot]``, ``analyze --csv``, ``reproduce --out`` and
  ``sweep(out=DIR)``, sent SIGINT, SIGTERM or SIGHUP (now and then a second
  one) at a random moment: early, uniformly over the run (its duration is
  measured on uninterrupted runs), or near its end.  The exit status is 0 or
  128 + the signal, the last stderr line ``viscoimpact: interrupted``, no
  traceback, no ``*.part``/``*.bak`` left, every output complete (row
  count, image trailer, the same bytes as an uninterrupted run) or absent.

Usage::

    python3 fuzz/fuzz_inputs.py --entry signals --n 20000 --seed 1
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import random
import re
import signal
import socket
import stat
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np  # noqa: E402

import fuzz_inputs as fz  # noqa: E402

# ---------------------------------------------------------------------------
# extremes

EXTREME = ["1e308", "-1e308", "1.7976931348623157e308", "1e309", "5e-324", "-5e-324",
           "1e-300", "1e-320", "2.2250738585072014e-308", "1" + "0" * 400,
           "-1" + "0" * 400, "0." + "0" * 400 + "1", "nan", "-nan", "NaN", "inf", "-inf",
           "Infinity", "-0", "-0.0", "0", "0.0", "1e300", "1e-30", "1e30", "1e-200",
           "1e200", "4.9e-324", "1e308 kg", "1e-300 g", "1e308 mm", "5e-324 ms",
           "1e400 m", "-0 mm", "nan g", "inf m/s"]
POINTS = ["1000000000000", "1000001", "2", "1", "0", "-1", "-0", "1" + "0" * 400,
          "1" + "0" * 5000, "1e3", "nan", "inf", "401", "1_000", "0x10", " 7 ", "١٠"]
#: the largest accepted: a real 1e6-row CSV (~8 s), so only now and then:
#: in 0.2 % of the ``--points`` inputs (0.03 % of all, ~30 in 1e5; it was 1 %,
#: ~150 in 1e5, ~20 min of the ~80 of a run)
POINTS_BIG = ["1000000", "999999"]
P_POINTS_BIG = 0.002
#: the share of ``analyze`` inputs that run the full Monte Carlo of the noise
#: (64 realisations, ~0.8 CPU-s a valid trace); the others run 8 (~0.15 s)
P_FULL_MC = 0.1
SIM_NUMERIC = ["--m", "--v0", "--h0", "--g"]
ANALYZE_NUMERIC = ["--m", "--v0", "--h0", "--g", "--radius", "--thickness", "--sigma-ref",
                   "--threshold", "--release", "--baseline", "--smooth", "--polarity"]
FIT_NUMERIC = ["--m", "--v0", "--h0", "--g", "--alpha", "--timeout", "--threshold",
               "--release", "--baseline"]
_WORD = re.compile(r"(?<![A-Za-z_])(-?inf|nan)(?![A-Za-z_])", re.I)
#: results that may be infinite, only without rebound (docs/guarantees.md section 3)
_INF_OK = {"duration", "time_of_max_displacement", "time_of_max_force", "max_displacement"}
_INF_ROWS = ("contact duration", "time of max displacement", "time of max force",
             "maximum displacement", "rebound")


def _extreme(r):
    return r.choice(EXTREME) if r.random() < 0.85 else fz.rnd_token(r)


def _set(opts, name, value):
    for o in opts:
        if o[0] == name:
            o[1:] = [value] * max(1, len(o) - 1)
            return
    opts.append([name, value])


def check_simulate_values(argv, code, out):
    """A ``simulate`` result shows no inf/NaN where finite input must give a
    finite value; None when it holds."""
    if code != 0 or "--help" in argv or "-h" in argv:
        return None
    if "--json" in argv:
        try:
            d = json.loads(out)
        except ValueError:
            return None                      # check_cli reports it
        for key in ("duration", "restitution", "max_displacement",
                    "time_of_max_displacement", "max_force", "time_of_max_force"):
            if d.get(key) is None and (d.get("rebound") or key not in _INF_OK):
                return f"JSON {key} is null (inf or NaN) with rebound={d.get('rebound')}"
        inputs = d.get("inputs", {})
        for k, v in _leaves(inputs):
            if v is None and k not in ("h0", "v0"):
                return f"JSON inputs.{k} is null (inf or NaN)"
        return None
    head, _, results = out.partition("\nresults\n")
    for line in head.splitlines()[2:]:
        if _WORD.search(line):
            return f"input row shows inf/nan: {line.strip()!r}"
    rebound = "yes (the impactor leaves" in results
    for line in results.splitlines():
        if _WORD.search(line) and (rebound or not line.strip().startswith(_INF_ROWS)
                                   or "nan" in line.lower()):
            return f"result row shows inf/nan: {line.strip()!r}"
    return None


def _leaves(d, prefix=""):
    if isinstance(d, dict):
        for k, v in d.items():
            yield from _leaves(v, f"{prefix}{k}.")
    elif isinstance(d, list):
        for v in d:
            yield from _leaves(v, prefix)
    else:
        yield prefix.rstrip("."), d


def fuzz_extremes(n, seed):
    """Every numeric option at the edges of double precision (see the module notes)."""
    r = random.Random(seed)
    problems = []
    prog = fz.Progress("extremes", n)
    with fz._in_tempdir() as tmp:
        keep = fz._setup_traces(tmp, r)
        for i in range(1, n + 1):
            k = r.random()
            if k < 0.6:
                model = r.choice(list(fz.MODELS))
                opts = [list(o) for o in fz.COMMON + fz.MODELS[model]]
                if r.random() < 0.4:
                    opts[1] = ["--v0", "1.0"]
                if r.random() < 0.3:
                    opts.append(["--g", "9.81"])
                names = SIM_NUMERIC + [o[0] for o in fz.MODELS[model]]
                for _ in range(r.choice([1, 1, 1, 2, 3])):
                    _set(opts, r.choice(names), _extreme(r))
                if r.random() < 0.25:
                    pts = r.choice(POINTS_BIG if r.random() < P_POINTS_BIG else POINTS)
                    opts += [["--points", pts],
                             ["--csv", r.choice(["/dev/null", "h.csv"])]]
                argv = ["simulate", model]
            elif k < 0.97:                   # (fit costs ~1 s an input: 3 % of them)
                opts = [["--m", "0.1"], [r.choice(["--v0", "--h0"]), "0.99"]]
                if r.random() < 0.4:
                    opts += [["--radius", "2.5e-3"], ["--thickness", "0.5e-3"]]
                for _ in range(r.choice([1, 1, 2, 3])):
                    _set(opts, r.choice(ANALYZE_NUMERIC), _extreme(r))
                argv = ["analyze", r.choice(["good.csv", "accel.csv"])]
                if "accel.csv" in argv:
                    opts += [["--accel-col", "a_g"], ["--signal-unit", "g"],
                             ["--time-unit", "ms"], ["--time-col", "time_ms"]]
            else:
                opts = [["--m", "0.1"], ["--v0", "1.0"], ["--model",
                                                          r.choice(fz.FIT_MODELS[:5])]]
                if r.random() < 0.15:
                    opts.append(["--linearity"])
                for _ in range(r.choice([1, 1, 2])):
                    _set(opts, r.choice(FIT_NUMERIC), _extreme(r))
                argv = ["fit", "good.csv"] + (["good.csv"] if ["--linearity"] in opts else [])
            if r.random() < 0.4:
                opts.append(["--json"])
            argv += [t for o in opts for t in o]
            if argv[0] == "fit":
                argv += ["--timeout", "20"]
            mc = 64 if argv[0] != "analyze" or r.random() < P_FULL_MC else 8
            with fz._fast_analysis(mc):
                code, out, err = fz.run_main(argv)
            p = fz.check_cli(argv, code, out, err)
            if p is None and argv[0] == "simulate":
                p = check_simulate_values(argv, code, out)
            if p is None:
                parts = [f for f in os.listdir(tmp) if f.endswith(".part")]
                p = f"temporary left: {parts}" if parts else None
            fz._clean(tmp, set(keep))
            prog.record(i, problems, argv, p)
    return problems


# ---------------------------------------------------------------------------
# special files

def _make_specials(tmp):
    """Special files in ``tmp``; returns {name: description} of what each is."""
    os.makedirs(os.path.join(tmp, "dir"), exist_ok=True)
    with open(os.path.join(tmp, "dir", "keep.txt"), "w") as fh:
        fh.write("keeps dir/ a folder\n")
    made = {os.path.join("dir", "keep.txt"): "file"}
    if hasattr(os, "mkfifo"):
        os.mkfifo(os.path.join(tmp, "fifo"))
        os.mkfifo(os.path.join(tmp, "fifo_read"))      # a reader is started for it
        made["fifo"] = made["fifo_read"] = "fifo"
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    sock.bind(os.path.join(tmp, "sock"))
    made["sock"] = "socket"
    for name, target in (("l_null", "/dev/null"), ("l_zero", "/dev/zero"), ("l_dir", "dir"),
                         ("l_fifo", "fifo"), ("l_sock", "sock"), ("dangling", "nowhere.csv"),
                         ("l_full", "/dev/full"), ("l_loop", "l_loop")):
        os.symlink(target, os.path.join(tmp, name))
        made[name] = "link"
    return made, sock


#: how long a FIFO output waits for its reader here (10 s in use): the reader
#: thread opens its FIFO within ~1 ms; one without a reader is an error after it
FIFO_WAIT = 0.02

SPECIAL_INPUTS = ["/dev/null", "/dev/zero", "/dev/urandom", "/dev/full", "fifo", "fifo_read",
                  "dir", "dir/", "sock", "l_null", "l_zero", "l_dir", "l_fifo", "l_sock",
                  "dangling", "l_loop", "/proc/self/status", "/proc/version", "/dev/stdin",
                  "/dev/fd/0", ".", "/", "/tmp"]
#: (not /dev/stdout or /dev/stderr: the harness's own; not /dev/urandom: a write
#: there feeds the kernel's entropy pool)
SPECIAL_OUTPUTS = ["/dev/null", "/dev/zero", "/dev/full", "fifo", "fifo_read", "dir", "sock",
                   "l_null", "l_zero", "l_dir", "l_fifo", "l_sock", "l_full", "dangling",
                   "l_loop", "/proc/self/status", "/proc/version"]
#: report folders (not "/" or "/tmp": a report would be written there)
SPECIAL_FOLDERS = SPECIAL_OUTPUTS + ["dir/", "/dev/stdin", ".", "/dev", "/proc/self"]


def _identity(path):
    """What ``path`` is (type, target of a link, device numbers)."""
    try:
        st = os.lstat(path)
    except OSError:
        return None
    link = os.readlink(path) if stat.S_ISLNK(st.st_mode) else None
    return stat.S_IFMT(st.st_mode), link, st.st_rdev, st.st_ino


@contextlib.contextmanager
def _reader(path, active):
    """A thread that reads the FIFO ``path`` to its end while the block runs."""
    import threading
    if not active:
        yield
        return
    stop = threading.Event()

    def read():
        while not stop.is_set():
            try:
                fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
            except OSError:
                return
            try:
                while not stop.is_set():
                    try:
                        chunk = os.read(fd, 1 << 16)
                    except BlockingIOError:
                        time.sleep(0.001)
                        continue
                    if not chunk:
                        time.sleep(0.001)        # no writer yet (or it has finished)
            finally:
                os.close(fd)
    th = threading.Thread(target=read, daemon=True)
    th.start()
    try:
        yield
    finally:
        stop.set()
        th.join(5)


def fuzz_specials(n, seed):
    """Special files as inputs and outputs (see the module notes)."""
    from viscoimpact import _files
    r = random.Random(seed)
    problems = []
    prog = fz.Progress("specials", n)
    saved_wait, _files.FIFO_WAIT = _files.FIFO_WAIT, FIFO_WAIT
    saved_hang, fz.HANG_SECONDS = fz.HANG_SECONDS, 60
    with fz._in_tempdir() as tmp, fz._fast_reproduce(), fz._fast_analysis(8):
        keep = set(fz._setup_traces(tmp, r))
        made, sock = _make_specials(tmp)
        watched = ["/dev/null", "/dev/zero", "/dev/full", "/dev/urandom", *made, "dir", "/dev",
                   "/proc/version"]
        ids = {p: _identity(p) for p in watched}
        try:
            for i in range(1, n + 1):
                k = r.random()
                special = r.choice(SPECIAL_OUTPUTS)
                # (the kinds that run a whole command before the special output is
                # written -- an analysis, ~0.15 CPU-s, a figure, ~0.3 s -- in fewer
                # inputs than before: the analysis 8 % (was 20 %), a real figure
                # 3 % (was 6 %); every special file is still each output of each)
                if k < 0.3:
                    model = r.choice(list(fz.MODELS))
                    argv = ["simulate", model] + [t for o in fz.COMMON + fz.MODELS[model]
                                                  for t in o]
                    if r.random() < 0.8:
                        argv += ["--csv", special]
                    if r.random() < 0.3:
                        argv += ["--plot", r.choice([special] * 4 + ["h.png", "h.svg"])]
                elif k < 0.62:
                    argv = ["analyze", r.choice(SPECIAL_INPUTS), "--m", "0.1", "--v0", "0.99"]
                elif k < 0.7:
                    argv = ["analyze", "good.csv", "--m", "0.1", "--v0", "0.99", "--csv",
                            special]
                elif k < 0.8:
                    files = [r.choice(SPECIAL_INPUTS)] + (["good.csv"] if r.random() < 0.5
                                                          else [])
                    argv = ["fit", *files, "--m", "0.1", "--v0", "1.0", "--timeout", "20"]
                else:
                    argv = ["reproduce", "--out", r.choice(SPECIAL_FOLDERS), "--no-progress",
                            "--skip-table1"]
                if r.random() < 0.3 and argv[0] != "reproduce":
                    argv.append("--json")
                # the reader thread only while a command may write to its FIFO
                # (it takes the GIL every millisecond)
                with _reader(os.path.join(tmp, "fifo_read"),
                             "fifo_read" in made and "fifo_read" in argv):
                    before = fz.snapshot(tmp)
                    code, out, err = fz.run_main(argv)
                    after = fz.snapshot(tmp)
                p = fz.check_cli(argv, code, out, err) or fz.check_files(code, before, after)
                if p is None:
                    changed = [q for q in watched if _identity(q) != ids[q]]
                    if changed:
                        p = f"special file(s) replaced or changed: {changed}"
                fz._clean(tmp, keep | set(made))
                prog.record(i, problems, argv, p)
        finally:
            sock.close()
            _files.FIFO_WAIT, fz.HANG_SECONDS = saved_wait, saved_hang
    return problems


# ---------------------------------------------------------------------------
# signals

SIGNALS = [signal.SIGINT, signal.SIGTERM] + ([signal.SIGHUP] if hasattr(signal, "SIGHUP")
                                             else [])


def _child(argv, folder, kind):
    """In the forked child: run the command in ``folder`` with stdout/stderr to
    files there; never returns."""
    code = 70
    blocked = set(SIGNALS)
    try:
        os.chdir(folder)
        for fd, name in ((1, ".stdout"), (2, ".stderr")):
            f = os.open(name, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
            os.dup2(f, fd)
            os.close(f)
        sys.stdout = open(1, "w", closefd=False)
        sys.stderr = open(2, "w", closefd=False)
        _mark_entered()
        if kind == "sweep":
            code = _sweep_child()
        else:
            from viscoimpact import cli
            code = cli.main(argv)
        # done: a signal from now on is held (the process only exits), so that a
        # kill by a signal means it came before the command started
        signal.pthread_sigmask(signal.SIG_BLOCK, blocked)
    except KeyboardInterrupt:           # before the command had started
        code = 199
    except BaseException:               # noqa: BLE001 - reported by the parent
        import traceback
        traceback.print_exc()
        code = 71
    finally:
        with contextlib.suppress(BaseException):
            signal.pthread_sigmask(signal.SIG_BLOCK, blocked)
            sys.stdout.flush()
            sys.stderr.flush()
        os._exit(code if isinstance(code, int) else 72)


#: the sweep of the children: (k0 values, tau values, chunk size); 8 chunks, as
#: many as the 60 x 60 / 400 of before (9), at a ninth of the impacts (~30 ms)
SWEEP = (20, 20, 50)


#: created by the child once the command's outermost ``interrupts()`` block has
#: installed its handlers (a signal before it has Python's default effect)
ENTERED = ".entered"


def _mark_entered():
    """In the child: ``interrupts().__enter__`` also creates ENTERED (in a critical
    section; a signal there is raised as at the first statement of the block),
    so that the parent knows whether a kill by a signal's default action came
    before the command had its handlers -- allowed -- or after, a defect.  (It
    went by the delay, 10 ms, before: a child not yet scheduled 22 ms after the
    fork at a load of 16 was reported, seed 151001 input 167.)"""
    from viscoimpact import _files
    real = _files.interrupts.__enter__

    def enter(self):
        res = real(self)
        try:
            with _files.critical():
                if not os.path.exists(ENTERED):
                    os.close(os.open(ENTERED, os.O_WRONLY | os.O_CREAT, 0o600))
        except KeyboardInterrupt:
            self.__exit__(*sys.exc_info())
            raise
        return res
    _files.interrupts.__enter__ = enter


def _sweep_child():
    """``sweep(out=DIR)`` as a program using it would call it: inside its own
    ``interrupts()`` block, so that the one line is printed before the
    handlers are restored (printed after them, a second signal could kill
    the child first: reported as "stopped part way", seed 154, input 6820,
    although the sweep had cleaned up)."""
    from viscoimpact import _files, sweep
    from viscoimpact.models.linear import StandardSolid
    nk, nt, chunk = SWEEP
    said = None

    def interrupted(exc):
        with _files.critical():
            print("viscoimpact: interrupted", file=sys.stderr, flush=True)
        return 128 + getattr(exc, "signum", signal.SIGINT)
    try:                                    # (as cli._common.run does)
        with _files.interrupts():
            try:
                sweep(StandardSolid, {"k0": np.linspace(1e6, 5e6, nk), "kinf": [3e5],
                                      "tau": np.linspace(1e-4, 1e-3, nt)},
                      fixed={"m": 0.1, "v0": 1.0}, out="out", chunk_size=chunk)
            except KeyboardInterrupt as exc:
                said = interrupted(exc)
                return said
            return 0
    except KeyboardInterrupt as exc:        # held back to the end of the block
        return said if said is not None else interrupted(exc)


#: ``simulate --points`` of the children: log-uniform in 2 ... POINTS_MAX (an
#: uninterrupted run of 2 ... 3000 points takes 5-30 ms of CPU: what a signal
#: must land in is the temporary's creation, the writes, the renames and the
#: clean-up, which are the same for 2 rows as for 150,000); a plot in P_PLOT
#: (was 0.1: a figure takes ~0.3 CPU-s, 10-40 times the CSV)
POINTS_MAX = 3000
P_PLOT = 0.05


def _command(r, kind):
    """(argv, {output: checker}) of one command of ``kind``."""
    if kind == "simulate":
        model = r.choice(list(fz.MODELS))
        argv = ["simulate", model] + [t for o in fz.COMMON + fz.MODELS[model] for t in o]
        npts = int(math.exp(r.uniform(math.log(2), math.log(POINTS_MAX))))
        argv += ["--csv", "h.csv", "--points", str(npts)]
        outs = {"h.csv": ("rows", npts + 1)}
        if r.random() < P_PLOT:
            fmt = r.choice(["png", "svg"])
            argv += ["--plot", f"h.{fmt}"]
            outs[f"h.{fmt}"] = ("image", fmt)
        if r.random() < 0.3:
            argv.append("--json")
        return argv, outs
    if kind == "analyze":
        return (["analyze", "../good.csv", "--m", "0.1", "--v0", "0.99", "--csv", "a.csv"],
                {"a.csv": ("same", "analyze")})
    if kind == "reproduce":
        return ["reproduce", "--out", "rep", "--no-progress", "--skip-table1"], \
            {"rep": ("report", None)}
    return ["sweep"], {"out": ("sweep", None)}


def _est_key(kind, argv):
    """What the duration of an uninterrupted run is measured for: the kind, and
    for ``simulate`` its plot format and ``--points`` to a third of a decade
    (a plot takes ~0.3 s, 10-30 times a CSV of up to 3000 rows)."""
    if kind != "simulate":
        return (kind,)
    plot = next((a.rsplit(".", 1)[1] for a in argv if a.startswith("h.") and
                 not a.endswith(".csv")), None)
    return (kind, plot, int(3 * math.log10(float(argv[argv.index("--points") + 1]))))


def _complete(path, how, refs):
    """None if the output ``path`` is complete, else what is wrong."""
    kind, arg = how
    try:
        if kind == "rows":
            with open(path, "rb") as fh:
                data = fh.read()
            lines = data.split(b"\n")
            if not data.endswith(b"\n") or len(lines) - 1 != arg or \
                    len(lines[-2].split(b",")) != 4:
                return f"{path}: {len(lines) - 1} lines, expected {arg} (truncated?)"
        elif kind == "image":
            with open(path, "rb") as fh:
                data = fh.read()
            ok = data.endswith(b"IEND\xaeB`\x82") if arg == "png" else \
                data.rstrip().endswith(b"</svg>")
            if not ok:
                return f"{path}: not a complete {arg} file ({len(data)} bytes)"
        elif kind == "same":
            with open(path, "rb") as fh:
                if fh.read() != refs[arg]:
                    return f"{path}: differs from an uninterrupted run"
        elif kind == "report":
            names = set(os.listdir(path))
            if "index.html" in names:
                with open(os.path.join(path, "index.html"), "rb") as fh:
                    if not fh.read().rstrip().endswith(b"</html>"):
                        return "index.html is incomplete"
                with open(os.path.join(path, "manifest.json")) as fh:
                    man = json.load(fh)
                for f in man["figures"]:
                    for name in f["images"] + f["csv"]:
                        if name not in names:
                            return f"index.html without its {name}"
        elif kind == "sweep":
            names = sorted(n for n in os.listdir(path) if n.endswith(".npy"))
            if names and len(names) != 7:
                return f"sweep left {len(names)} of its 7 outputs: {names}"
            for name in names:
                if np.load(os.path.join(path, name)).shape != (SWEEP[0], 1, SWEEP[1]):
                    return f"{name} has the wrong shape"
    except (OSError, ValueError, KeyError) as exc:
        return f"{path}: unreadable output ({type(exc).__name__}: {exc})"
    return None


def _leftovers(folder):
    bad = []
    for root, _, files in os.walk(folder):
        bad += [os.path.join(root, f) for f in files if f.endswith((".part", ".bak"))]
    return bad


def check_interrupted(kind, code, sigs, out, err, folder, outs, refs, early):
    """The contract of an interrupted (or finished) command, sent the signals
    ``sigs`` (the first, and maybe a second one); None if it holds."""
    if "Traceback" in err or "Traceback" in out:
        text = (err if "Traceback" in err else out).strip()
        return f"traceback: {text[:400]!r} ... {text[-400:]!r}"
    left = _leftovers(folder)
    if left:
        return (f"temporaries left: {[os.path.relpath(p, folder) for p in left]} (exit "
                f"{code!r}, stderr {err.strip()[-200:]!r})")
    sig = sigs[0]
    lines = err.strip("\n").split("\n") if err.strip() else []
    said = bool(lines) and lines[-1] == "viscoimpact: interrupted"
    if isinstance(code, tuple) and code[0] == "signal" or code == 199:
        # Python's default action (or KeyboardInterrupt before cli.main): only
        # before the command started; after it restored the handlers (then it
        # has finished, or said it was interrupted); or from a second signal
        # after the command had handled the first
        killer = code[1] if isinstance(code, tuple) else signal.SIGINT
        if killer not in sigs:
            return f"killed by signal {killer} (sent {sigs})"
        started = out or err.strip() or any(os.path.exists(os.path.join(folder, o))
                                            for o in outs)
        if not started:
            if os.path.exists(os.path.join(folder, ENTERED)):
                return (f"killed by signal {killer} (or KeyboardInterrupt) although the "
                        f"command had its handlers (exit {code!r})")
        elif not (said and len(sigs) > 1):
            # finished: its result printed (a sweep prints none: its seven
            # outputs complete; seed 158002, input 11308, a SIGTERM after the
            # sweep had returned and its block had restored the handlers)
            finished = (out.endswith("\n") or kind == "sweep") and all(
                os.path.exists(os.path.join(folder, o)) and not _complete(
                    os.path.join(folder, o), how, refs)
                and (how[0] != "sweep" or len(os.listdir(os.path.join(folder, o))) == 7)
                for o, how in outs.items())
            if not finished:
                return f"stopped by signal {killer} part way: {err[-200:]!r}"
    elif code not in (0, *(128 + s for s in sigs)):
        return f"exit status {code!r}, expected 0 or 128 + one of {sigs}: {err.strip()[-200:]!r}"
    elif code != 0:
        if not said:
            return f"last stderr line is not 'viscoimpact: interrupted': {err[-200:]!r}"
        # the lines an uninterrupted run prints on stderr may come first (the
        # signal landed after them: reproduce's summary, seed 148, input 166)
        if any(not ln.startswith(("viscoimpact: wrote ", "viscoimpact reproduce: "))
               for ln in lines[:-1]):
            return f"other stderr lines: {err[-300:]!r}"
    for name, how in outs.items():
        path = os.path.join(folder, name)
        if not os.path.exists(path):
            if code == 0 and how[0] != "sweep":
                return f"exit 0 without {name}"
            continue
        if how[0] == "sweep" and code == 0 and len(os.listdir(path)) != 7:
            return "exit 0 without all sweep outputs"
        p = _complete(path, how, refs)
        if p:
            return p
    return None


def _run_forked(argv, folder, kind, sig, delay, second):
    """Fork, run, signal after ``delay`` s (and ``second`` s later again, if
    given); return (status, seconds, stdout, stderr)."""
    ready_r, ready_w = os.pipe()
    pid = os.fork()
    if pid == 0:                         # pragma: no cover - the child
        try:
            os.close(ready_r)
            # ready: CPython has finished its after-fork clean-up, which drops a
            # signal that arrives before it (a harness artefact, not the command's)
            os.write(ready_w, b"1")
            os.close(ready_w)
            _child(argv, folder, kind)
        except BaseException:            # noqa: BLE001 - never back into the harness
            pass
        finally:
            os._exit(199)
    os.close(ready_w)
    os.read(ready_r, 1)
    os.close(ready_r)
    t0 = time.perf_counter()
    status = None
    if sig is not None:
        end = t0 + delay
        while time.perf_counter() < end:
            done, st = os.waitpid(pid, os.WNOHANG)
            if done:
                status = st
                break
            time.sleep(min(0.001, max(end - time.perf_counter(), 0)))
        if status is None:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, sig)
            if second is not None:
                time.sleep(second)
                with contextlib.suppress(ProcessLookupError):
                    os.kill(pid, _second_signal(sig))
    if status is None:
        deadline = time.perf_counter() + fz.HANG_SECONDS
        while True:
            done, status = os.waitpid(pid, os.WNOHANG)
            if done:
                break
            if time.perf_counter() > deadline:
                os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
                return ("hang", None), time.perf_counter() - t0, "", ""
            time.sleep(0.002)
    dt = time.perf_counter() - t0
    if os.WIFSIGNALED(status):
        code = ("signal", os.WTERMSIG(status))
    else:
        code = os.WEXITSTATUS(status)
    read = (lambda n: open(os.path.join(folder, n), errors="replace").read()
            if os.path.exists(os.path.join(folder, n)) else "")
    return code, dt, read(".stdout"), read(".stderr")


def _second_signal(sig):
    return signal.SIGTERM if sig != signal.SIGTERM else signal.SIGINT


def fuzz_signals(n, seed):
    """Signals at random moments of real (forked) commands (see the module notes)."""
    import shutil
    if not hasattr(os, "fork"):
        raise SystemExit("the signals entry needs os.fork (POSIX)")
    r = random.Random(seed)
    problems = []
    prog = fz.Progress("signals", n)
    # (analyze: 1 in 9, was 2 in 10: its analysis takes ~0.15 CPU-s, more than
    # the rest of a simulate, reproduce or sweep run together)
    kinds = ["simulate"] * 6 + ["analyze", "reproduce", "sweep"]
    est = {}                             # _est_key -> running mean of an uninterrupted run [s]
    refs = {}
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    with fz._in_tempdir() as tmp, fz._fast_reproduce(), fz._fast_analysis(8):
        fz._write_good(os.path.join(tmp, "good.csv"), r)
        # warm up in this process: every import and cache the children then share;
        # the reference output of analyze, run as the children run it
        os.mkdir(os.path.join(tmp, "ref"))
        os.chdir(os.path.join(tmp, "ref"))
        try:
            fz.run_main(_command(r, "analyze")[0])
            with open("a.csv", "rb") as fh:
                refs["analyze"] = fh.read()
            # sweep(out=DIR) too, as the commands below: its lazy imports (a signal
            # in importlib's module-lock callback during one is printed as
            # "Exception ignored in ..." and lost: a defect of the interrupt
            # handling reported separately, seed 5 input 74 of the signals entry)
            _sweep_child()
        finally:
            os.chdir(tmp)
        fz.run_main(["simulate", "kelvin-voigt", "--m", "0.1", "--v0", "1", "--k", "1e5",
                     "--b", "20", "--csv", "w.csv", "--plot", "w.png"])
        fz.run_main(["reproduce", "--out", "w", "--no-progress", "--skip-table1"])
        import viscoimpact.sweep  # noqa: F401
        for i in range(1, n + 1):
            kind = r.choice(kinds)
            argv, outs = _command(r, kind)
            folder = os.path.join(tmp, f"c{i % 4}")
            shutil.rmtree(folder, ignore_errors=True)
            os.mkdir(folder)
            key = _est_key(kind, argv)
            calibrate = key not in est or r.random() < 0.05
            sig = None if calibrate else r.choice(SIGNALS)
            early = False
            delay = second = None
            if sig is not None:
                T = est[key]
                k = r.random()
                if k < 0.15:
                    delay, early = r.uniform(0.0, 0.002), True
                elif k < 0.8:
                    delay = r.uniform(0.0, 1.2 * T)
                else:
                    delay = r.uniform(0.8 * T, 1.3 * T)
                if r.random() < 0.1:
                    second = r.uniform(0.0, 0.01)
            code, dt, out, err = _run_forked(argv, folder, kind, sig, delay or 0.0, second)
            if sig is None:
                est[key] = dt if key not in est else 0.8 * est[key] + 0.2 * dt
                p = None if code == 0 else f"uninterrupted run failed: {code} {err[-300:]!r}"
                if p is None:
                    p = check_interrupted(kind, code, [signal.SIGINT], out, err, folder, outs,
                                          refs, False)
            elif code == ("hang", None):
                p = f"no exit {fz.HANG_SECONDS} s after the signal"
            else:
                sigs = [sig] + ([_second_signal(sig)] if second is not None else [])
                p = check_interrupted(kind, code, sigs, out, err, folder, outs, refs,
                                      early or (delay or 0) < 0.01)
            what = (argv, signal.Signals(sig).name if sig else None, round(delay or 0, 4),
                    second)
            prog.record(i, problems, what, p)
    return problems


ENTRIES = {"extremes": fuzz_extremes, "specials": fuzz_specials, "signals": fuzz_signals}

if __name__ == "__main__":
    sys.exit(fz.main())
