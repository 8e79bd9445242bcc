"""Interrupts keep the output contract (issue 14, item 8): Ctrl-C, SIGTERM and
SIGHUP stop a command with the one line ``viscoimpact: interrupted``, exit
status 128 + the signal number, and leave no temporary and no partial file.

Before the fix, Ctrl-C during ``simulate --csv`` printed a 13-line
KeyboardInterrupt traceback, SIGTERM/SIGHUP killed the process with its
``.F.XXXX.part`` (58 MB) left in the folder, and ``sweep(out=DIR)`` left its
``.npy.part`` files.  The subprocess tests send real signals at several
moments of a real run; the in-process tests pin the rules of
:class:`viscoimpact._files.interrupts`.
"""

import os
import random
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from viscoimpact import _files, cli

pytestmark = pytest.mark.skipif(not hasattr(signal, "SIGHUP"), reason="POSIX signals")

SIM = ["simulate", "standard-solid", "--m", "0.1", "--h0", "0.05", "--k0", "3e6",
       "--kinf", "3e5", "--tau", "3.5e-4"]
POINTS = 200_000
SIGNALS = {"SIGINT": signal.SIGINT, "SIGTERM": signal.SIGTERM, "SIGHUP": signal.SIGHUP}


def _start(args, cwd):
    env = dict(os.environ, PYTHONUNBUFFERED="1", OPENBLAS_NUM_THREADS="1")
    return subprocess.Popen([sys.executable, *args], cwd=cwd, env=env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)


def _wait_for_part(proc, folder, timeout=120.0):
    """Block until a ``*.part`` temporary exists in ``folder`` (the command is
    writing) or the process has ended; return whether one was seen."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if any(n.endswith(".part") for n in os.listdir(folder)):
            return True
        if proc.poll() is not None:
            return False
        time.sleep(0.002)
    raise AssertionError("no temporary appeared")


def _interrupt(proc, signum, delay):
    time.sleep(delay)
    try:
        proc.send_signal(signum)
    except ProcessLookupError:
        pass
    out, err = proc.communicate(timeout=300)
    return proc.returncode, out, err


def _check_csv(path, rows):
    """``path`` is a complete history CSV of ``rows`` data rows."""
    with open(path) as fh:
        lines = fh.read().splitlines()
    assert lines[0] == "t_s,x_m,v_m_per_s,F_N" and len(lines) == rows + 1
    assert float(lines[-1].split(",")[0]) > 0


@pytest.mark.parametrize("name", list(SIGNALS))
def test_simulate_csv_interrupted_while_writing(tmp_path, name):
    """Signals at several moments after the temporary appeared (0 to ~1 s into
    the writing of a 200,000-row CSV): never a traceback, never a ``.part``;
    the CSV is complete or absent; an interrupted run says so in one line."""
    signum = SIGNALS[name]
    rng = random.Random(f"{name}-14")
    delays = [0.0, rng.uniform(0.01, 0.3), rng.uniform(0.3, 1.0)]
    interrupted = 0
    for delay in delays:
        folder = tmp_path / f"d{delay:.3f}"
        folder.mkdir()
        proc = _start(["-m", "viscoimpact", *SIM, "--csv", "h.csv", "--points", str(POINTS)],
                      folder)
        _wait_for_part(proc, folder)
        code, out, err = _interrupt(proc, signum, delay)
        names = sorted(os.listdir(folder))
        assert "Traceback" not in err, err
        assert not [n for n in names if n.endswith(".part")], names
        if code == 128 + signum:
            interrupted += 1
            assert err == "viscoimpact: interrupted\n", err
            if names:                       # only if the signal came after the commit
                assert names == ["h.csv"]
                _check_csv(folder / "h.csv", POINTS)
        else:
            # the signal came too late: a normal run, or one that had finished (its
            # message printed, the CSV complete) when the signal's default action,
            # restored at the command's end, ended the exiting interpreter (seen
            # once in a fresh-clone CI: -15 after "wrote h.csv")
            assert code == 0 or (code == -signum and err.startswith("viscoimpact: wrote h.csv")), \
                (code, err)
            assert names == ["h.csv"]
            _check_csv(folder / "h.csv", POINTS)
    assert interrupted >= 2                 # the early signals did interrupt it


def test_simulate_csv_and_plot_interrupted_leave_neither(tmp_path):
    """Two outputs of one command: an interrupt while the first is written
    leaves neither (and no temporary)."""
    pytest.importorskip("matplotlib")
    proc = _start(["-m", "viscoimpact", *SIM, "--csv", "h.csv", "--plot", "h.png",
                   "--points", str(POINTS)], tmp_path)
    _wait_for_part(proc, tmp_path)
    code, out, err = _interrupt(proc, signal.SIGTERM, 0.05)
    assert code == 128 + signal.SIGTERM and err == "viscoimpact: interrupted\n"
    assert os.listdir(tmp_path) == []


_SWEEP = """
import sys
import numpy as np
import viscoimpact as vi
from viscoimpact.models.linear import StandardSolid
try:
    vi.sweep(StandardSolid, {"k0": np.linspace(1e6, 5e6, 400), "kinf": [3e5],
                             "tau": np.linspace(1e-4, 1e-3, 400)},
             fixed={"m": 0.1, "v0": 1.0}, out=sys.argv[1], chunk_size=4000)
except KeyboardInterrupt as exc:
    print(type(exc).__name__, getattr(exc, "signum", None))
    sys.exit(3)
print("done")
"""


@pytest.mark.parametrize("name,delays", [("SIGTERM", (0.0, 0.3)), ("SIGHUP", (0.1,)),
                                         ("SIGINT", (0.1,))])
def test_sweep_out_dir_interrupted_leaves_no_part_files(tmp_path, name, delays):
    signum = SIGNALS[name]
    script = tmp_path / "sweep_script.py"
    script.write_text(_SWEEP)
    out = tmp_path / "out"
    out.mkdir()
    for delay in delays:
        proc = _start([str(script), str(out)], tmp_path)
        assert _wait_for_part(proc, out)
        code, stdout, err = _interrupt(proc, signum, delay)
        names = sorted(os.listdir(out))
        assert not [n for n in names if n.endswith(".part")], names
        if code == 3:
            assert stdout.split() == ["Interrupted", str(int(signum))]
            assert names == []              # no result that looks complete
        else:                               # finished before the signal
            assert code == 0 and stdout.strip() == "done", (code, err)
            assert len(names) == 7 and np.load(out / "duration.npy").shape == (400, 1, 400)


# --- in process: the rules of _files.interrupts ------------------------------
def test_sigterm_raises_interrupted_inside_the_block_only():
    before = signal.getsignal(signal.SIGTERM)
    assert before == signal.SIG_DFL
    with pytest.raises(_files.Interrupted) as info:
        with _files.interrupts():
            os.kill(os.getpid(), signal.SIGTERM)
            for _ in range(10 ** 6):        # the handler runs at the next bytecode
                pass
    assert info.value.signum == signal.SIGTERM and isinstance(info.value, KeyboardInterrupt)
    assert _files.exit_status(info.value) == 143
    assert signal.getsignal(signal.SIGTERM) == before          # restored
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def _interrupted_in_a_finaliser(before=None):
    """Inside ``interrupts()``, SIGTERM sent from a weak-reference callback
    (after ``before()``, if given), then 10 s of work: returns (whether the
    work ran to its end, the Interrupted raised)."""
    import weakref

    class A:
        pass
    went_on = False
    with pytest.raises(_files.Interrupted) as info:
        with _files.interrupts():
            a = A()

            def cb(ref):
                if before is not None:
                    before()
                os.kill(os.getpid(), signal.SIGTERM)
                sum(range(1000))            # the handler runs here, in the callback
            r = weakref.ref(a, cb)          # noqa: F841 - kept alive for its callback
            del a
            deadline = time.monotonic() + 10.0
            while time.monotonic() < deadline:
                sum(range(1000))
            went_on = True
    return went_on, info.value


def test_a_signal_that_lands_in_a_finaliser_is_not_lost(capfd):
    """A weak-reference callback (matplotlib's while a figure is torn down,
    importlib's module lock during a lazy import) in which the handler raised:
    Python printed "Exception ignored in ..." and dropped the interrupt, and the
    command went on (fuzz ``signals`` entry, seed 152).  It is sent again."""
    hook = sys.unraisablehook
    went_on, exc = _interrupted_in_a_finaliser()
    assert not went_on
    assert exc.signum == signal.SIGTERM
    assert "Exception ignored" not in capfd.readouterr().err
    assert sys.unraisablehook is hook                          # restored
    assert signal.getsignal(signal.SIGTERM) == signal.SIG_DFL


def test_a_signal_that_lands_in_the_resending_hook_is_not_printed(capfd, monkeypatch):
    """The hook that sends a lost interrupt again starts a thread, whose start
    waits on a lock: the resent signal (or a second one) landed there, the
    handler raised inside the hook, and Python printed 'Exception ignored in
    sys.unraisablehook' with a traceback (fuzz ``signals`` seed 154, 14
    inputs).  Here a signal is sent inside the hook, before the thread starts:
    it is not raised there, and the interrupt still reaches the code."""
    import threading

    start = threading.Thread.start

    def start_after_a_signal(self):
        os.kill(os.getpid(), signal.SIGTERM)
        sum(range(1000))                    # the handler runs here, in the hook
        return start(self)
    went_on, exc = _interrupted_in_a_finaliser(
        lambda: monkeypatch.setattr(threading.Thread, "start", start_after_a_signal))
    monkeypatch.undo()
    assert not went_on
    assert exc.signum == signal.SIGTERM
    err = capfd.readouterr().err
    assert "Exception ignored" not in err and "Traceback" not in err
    assert signal.getsignal(signal.SIGTERM) == signal.SIG_DFL


def _failing_finaliser(before=None):
    """A weak-reference callback that raises KeyError (after ``before()``)."""
    import weakref

    class A:
        pass
    a = A()

    def cb(ref):
        if before is not None:
            before()
        raise KeyError("half-updated")
    r = weakref.ref(a, cb)
    del a
    return r


def test_a_finaliser_failing_after_the_interrupt_is_not_printed(monkeypatch):
    """matplotlib's ``CallbackRegistry._remove_proxy`` (a weak-reference
    callback) failed on the registry that the interrupt had left half-updated
    while the command unwound: Python printed 'Exception ignored in ...' with
    its traceback (fuzz ``signals`` seed 164, 3 inputs).  After the interrupt
    such an error is its consequence and is not printed (not passed to the
    hook in place); before it, it is."""
    seen = []
    monkeypatch.setattr(sys, "unraisablehook", lambda u: seen.append(u.exc_value))
    with pytest.raises(_files.Interrupted):
        with _files.interrupts():
            try:
                os.kill(os.getpid(), signal.SIGTERM)
                time.sleep(1.0)
            finally:
                _failing_finaliser()         # collected while the interrupt unwinds
    assert seen == []
    with _files.interrupts():
        _failing_finaliser()
    assert [type(e) for e in seen] == [KeyError]


def test_a_lost_signal_is_raised_when_its_block_ends_first(capfd, monkeypatch):
    """A signal lost in a finaliser just before the block ends, before the
    thread has sent it again: the end of the block raises it (after the
    handlers are restored, as for one held by a critical section), never
    the default action of a late resend."""
    import weakref

    class A:
        pass

    monkeypatch.setattr(_files, "_resend", lambda signum: None)   # never in time
    with pytest.raises(_files.Interrupted) as info:
        with _files.interrupts():
            a = A()

            def cb(ref):
                os.kill(os.getpid(), signal.SIGHUP)
                sum(range(1000))
            r = weakref.ref(a, cb)          # noqa: F841
            del a
    assert info.value.signum == signal.SIGHUP
    assert "Exception ignored" not in capfd.readouterr().err
    assert signal.getsignal(signal.SIGHUP) == signal.SIG_DFL


def test_a_handler_of_the_callers_is_kept():
    seen = []
    old = signal.signal(signal.SIGHUP, lambda s, f: seen.append(s))
    try:
        with _files.interrupts():
            os.kill(os.getpid(), signal.SIGHUP)
            time.sleep(0.01)
        assert seen == [signal.SIGHUP]
    finally:
        signal.signal(signal.SIGHUP, old)


def test_a_signal_in_a_critical_section_waits_for_its_end(tmp_path):
    log = []
    with pytest.raises(_files.Interrupted):
        with _files.interrupts():
            with _files.critical():
                os.kill(os.getpid(), signal.SIGTERM)
                time.sleep(0.01)
                log.append("section finished")
            log.append("not reached")
    assert log == ["section finished"]


def test_one_signal_is_raised_the_clean_up_is_not_interrupted(tmp_path):
    log = []
    with pytest.raises(_files.Interrupted):
        with _files.interrupts():
            try:
                os.kill(os.getpid(), signal.SIGTERM)
                time.sleep(0.01)
            finally:
                os.kill(os.getpid(), signal.SIGINT)   # a second signal: ignored
                time.sleep(0.01)
                log.append("clean-up finished")
    assert log == ["clean-up finished"]


def test_tracked_temporaries_are_removed_when_the_block_fails(tmp_path):
    part = tmp_path / ".x.part"
    part.write_text("half")
    with pytest.raises(_files.Interrupted):
        with _files.interrupts():
            _files.track_temporary(part)
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(0.01)
    assert not part.exists()
    kept = tmp_path / ".y.part"
    kept.write_text("renamed later")
    with _files.interrupts():
        _files.track_temporary(kept)
    assert kept.exists()                    # success: nothing is removed


def test_pending_outputs_interrupted_mid_write(tmp_path):
    with pytest.raises(_files.Interrupted):
        with _files.interrupts():
            with _files.PendingOutputs() as po:
                with po.open(tmp_path / "a.csv", "--csv") as fh:
                    fh.write("x" * 1000)
                    os.kill(os.getpid(), signal.SIGHUP)
                    time.sleep(0.01)
    assert os.listdir(tmp_path) == []


def test_main_in_process_interrupted(tmp_path, capsys, monkeypatch):
    """cli.main: the command's own clean-up and the one line, exit 143."""
    from viscoimpact.cli import simulate

    def slow_history(res, args, outputs):
        with outputs.open(tmp_path / "h.csv", "--csv") as fh:
            fh.write("t_s\n")
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(0.01)
        return []
    monkeypatch.setattr(simulate, "_write_history", slow_history)
    code = cli.main([*SIM, "--csv", str(tmp_path / "h.csv")])
    assert code == 143
    assert capsys.readouterr().err == "viscoimpact: interrupted\n"
    assert os.listdir(tmp_path) == []
    assert signal.getsignal(signal.SIGTERM) == signal.SIG_DFL


def test_a_signal_resent_while_its_line_is_printed_is_not_printed_again(tmp_path, capfd,
                                                                         monkeypatch):
    """A signal lost in a finaliser is sent again until ordinary code raises
    it; here the command's error after it (a consequence of the interrupt)
    became the Interrupted first, and the resent signal landed in the critical
    section of the line: it was raised at its end, and ``viscoimpact:
    interrupted`` was printed twice (fuzz ``signals`` seed 164, input 13641
    of shard 1).  The line is printed once, exit 143."""
    import weakref

    from viscoimpact.cli import _common, simulate

    monkeypatch.setattr(_files, "_resend", lambda signum: None)   # sent below instead

    def lost_then_failed(res, args, outputs):
        class A:
            pass
        a = A()

        def cb(ref):
            os.kill(os.getpid(), signal.SIGTERM)
            sum(range(1000))                # the handler runs here, in the callback
        r = weakref.ref(a, cb)              # noqa: F841
        del a
        raise RuntimeError("a consequence of the interrupt")
    monkeypatch.setattr(simulate, "_write_history", lost_then_failed)
    say, sent = _common.say, []

    def say_as_the_signal_is_resent(line, stream=None):
        if not sent:                        # the resending thread's signal, once
            sent.append(os.kill(os.getpid(), signal.SIGTERM))
            sum(range(1000))
        say(line, stream)
    monkeypatch.setattr(_common, "say", say_as_the_signal_is_resent)
    code = cli.main([*SIM, "--csv", str(tmp_path / "h.csv")])
    assert code == 143
    assert capfd.readouterr().err == "viscoimpact: interrupted\n"
    assert signal.getsignal(signal.SIGTERM) == signal.SIG_DFL


def test_a_status_line_is_written_whole_before_the_interrupt():
    """``print`` wrote a line and its newline apart; a SIGTERM between them
    joined it to the next line (fuzz ``signals`` seed 156: ``wrote h.csv
    (...)viscoimpact: interrupted``).  ``say`` writes it in one piece, in a
    critical section: the signal is raised after it."""
    from viscoimpact.cli._common import say

    class Stream:
        def __init__(self):
            self.parts = []

        def write(self, text):
            os.kill(os.getpid(), signal.SIGTERM)
            sum(range(10000))                   # the handler would run here
            self.parts.append(text)

        def flush(self):
            pass
    s = Stream()
    with pytest.raises(_files.Interrupted):
        with _files.interrupts():
            say("viscoimpact: wrote h.csv (2 rows)", s)
            deadline = time.monotonic() + 10.0
            while time.monotonic() < deadline:
                sum(range(1000))
    assert s.parts == ["viscoimpact: wrote h.csv (2 rows)\n"]
