"""A seeded slice of the fuzzing harness (fuzz/fuzz_inputs.py) in CI, and the
regression tests of the bugs it found.

The full runs (>= 1e5 inputs per entry point) are made on demand:
``python3 fuzz/fuzz_inputs.py --entry all --n 100000``.
"""

import importlib.util
import json
import os
import pathlib
import signal
import sys

import pytest

from viscoimpact import cli
from viscoimpact.cli._common import quantity

_spec = importlib.util.spec_from_file_location(
    "fuzz_inputs", pathlib.Path(__file__).resolve().parents[2] / "fuzz" / "fuzz_inputs.py")
fuzz = importlib.util.module_from_spec(_spec)
sys.modules.setdefault("fuzz_inputs", fuzz)       # the module fuzz_edges.py imports
_spec.loader.exec_module(fuzz)


@pytest.mark.parametrize("entry,n", [("units", 3000), ("simulate", 300), ("analyze", 200),
                                     ("fit", 40), ("reproduce", 120)])
def test_fuzz_slice_finds_nothing(entry, n):
    if entry in ("analyze", "fit") and "analyze" not in cli.build_parser().format_help():
        pytest.skip("the analyze command is not installed")
    if entry == "reproduce":
        pytest.importorskip("matplotlib")
    fuzz.Progress.every = 0
    problems = fuzz.ENTRIES[entry](n, seed=20261214)
    assert not problems, problems[:5]


@pytest.mark.parametrize("entry,n", [("extremes", 150), ("specials", 120)])
def test_fuzz_slice_edges_finds_nothing(entry, n):
    """issue 14: extreme numbers (``--points`` too) and special files as inputs
    and outputs (fuzz/fuzz_edges.py)."""
    if entry == "specials":
        pytest.importorskip("matplotlib")
    fuzz.Progress.every = 0
    problems = fuzz.entry(entry)(n, seed=20261217)
    assert not problems, problems[:5]


@pytest.mark.skipif(not hasattr(os, "fork") or not hasattr(signal, "SIGHUP"),
                    reason="forked subprocesses and POSIX signals")
def test_fuzz_slice_signals_finds_nothing():
    """issue 14: SIGINT/SIGTERM/SIGHUP at random moments of real (forked)
    commands: exit status, the one line, no temporary, outputs complete or absent."""
    pytest.importorskip("matplotlib")
    fuzz.Progress.every = 0
    problems = fuzz.entry("signals")(40, seed=20261217)
    assert not problems, problems[:5]


def test_fuzz_slice_trace_csv():
    try:
        cli.build_parser().parse_args(["analyze", "--help"])
    except SystemExit:
        pass
    if "analyze" not in cli.build_parser().format_help():
        pytest.skip("the analyze command is not installed")
    problems = fuzz.ENTRIES["trace"](150, seed=7)
    assert not problems, problems[:5]


# regressions found by the fuzzer: pint's parser raised AssertionError,
# tokenize.TokenError and ZeroDivisionError through argparse (tracebacks)
@pytest.mark.parametrize("text", ["100000 m/", "2**1024 (", "1/0", "1 / 0 m", "2.5   **"])
def test_unit_parser_errors_are_value_errors(text):
    with pytest.raises(ValueError, match="m"):
        quantity(text, "m", "kg")


def test_extreme_mass_is_a_clear_error(capsys):
    code = cli.main(["simulate", "maxwell", "--m", "1e-320", "--v0", "1", "--k", "1e5",
                     "--b", "50"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "supported range" in err


def test_dimensionless_option_with_a_unit_is_a_one_line_error(capsys):
    """`fit --alpha "3.14159 s"`: pint could not parse the target unit "-" and
    raised AssertionError through argparse (found by the fit entry of the fuzzer)."""
    code = cli.main(["fit", "nofile.csv", "--m", "0.1", "--v0", "1", "--alpha", "3.14159 s"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "alpha" in err and "Traceback" not in err


# session 3: found by the fit entry (seed 16, input 11014): g = 1e300 made the
# trace's displacement 1e296 m, its energies overflowed (inf, and a NaN energy
# residual printed by `analyze`), and the starting value of K raised
# OverflowError from x_m ** (n + 1): "internal error", exit 1
@pytest.fixture
def force_trace(tmp_path, monkeypatch):
    import random
    fuzz._write_good(str(tmp_path / "good.csv"), random.Random(0))
    monkeypatch.chdir(tmp_path)
    return "good.csv"


@pytest.mark.parametrize("command", [
    ["fit", "good.csv", "--m", "0.1", "--v0", "1.0", "--model", "hunt-crossley",
     "--g", "1e300", "--timeout", "20"],
    ["analyze", "good.csv", "--m", "0.1", "--v0", "1.0", "--g", "1e300"],
    ["analyze", "good.csv", "--m", "0.1", "--v0", "1.0", "--g", "1e200", "--json"],
])
def test_overflowing_gravity_is_a_one_line_error(force_trace, capsys, command):
    code = cli.main(command)
    out, err = capsys.readouterr()
    assert code == 2 and err.count("\n") == 1 and out == ""
    assert "floating-point range" in err and "g=1e+" in err and "W_g = inf" in err


def test_fit_whose_residuals_overflow_the_solver_is_a_one_line_error(force_trace, capsys):
    """v0 = 1e150 m/s: the analysis is finite, but the residuals are ~1e152 and
    scipy's least_squares raised its own "array must not contain infs or NaNs"
    (exit 2, but naming nothing); before the K fix it was an OverflowError."""
    code = cli.main(["fit", "good.csv", "--m", "0.1", "--v0", "1e150", "--model", "hertz",
                     "--timeout", "20"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1
    assert "least-squares solver failed near {'K': " in err and "units" in err


@pytest.mark.parametrize("model,key", [("hertz", "K"), ("hunt-crossley", "K"),
                                       ("qlv", "A"), ("nonlinear-kelvin-voigt", "k")])
def test_starting_values_that_overflow_are_a_value_error(model, key):
    from viscoimpact.identify import families as identify
    fam, _ = identify.family_of(model)
    with pytest.raises(ValueError, match=f"no automatic starting value of {key} for {model}"):
        identify._guess_one(fam, 0.1, 1.0, 6e-4, 0.5, 1e296, 400.0)
    # and a moderate trace still gives finite, positive values
    start = identify._guess_one(fam, 0.1, 1.0, 6e-4, 0.5, 1e-3, 400.0)
    assert all(v > 0 and v < float("inf") for v in start.values())


def test_interrupted_after_the_summary_is_not_a_problem(tmp_path):
    """signals, seed 148, input 166: SIGINT after reproduce printed its summary line
    (on stderr, before 'viscoimpact: interrupted') was reported as 'other stderr lines'."""
    fuzz.entry("signals")                       # imports fuzz_edges
    edges = sys.modules["fuzz_edges"]
    err = ("viscoimpact reproduce: 1 figures, 3 CSV files and the errata table in 0.1 s; "
           "open the report in a browser:\nviscoimpact: interrupted\n")
    assert edges.check_interrupted("reproduce", 130, [signal.SIGINT], "", err, str(tmp_path),
                                   {}, {}, False) is None
    bad = "something else\nviscoimpact: interrupted\n"
    assert "other stderr lines" in edges.check_interrupted(
        "reproduce", 130, [signal.SIGINT], "", bad, str(tmp_path), {}, {}, False)


def test_shards_split_the_inputs_and_derive_their_seeds():
    """``--jobs J`` / ``--shard I/J``: the shares of --n sum to it, the seeds
    are 1000 * SEED + I (SEED itself for one job)."""
    assert [fuzz.fuzz_jobs.shard_inputs(10, i, 3) for i in (1, 2, 3)] == [4, 3, 3]
    assert sum(fuzz.fuzz_jobs.shard_inputs(100_001, i, 2) for i in (1, 2)) == 100_001
    assert [fuzz.fuzz_jobs.shard_seed(148, i, 2) for i in (1, 2)] == [148001, 148002]
    assert fuzz.fuzz_jobs.shard_seed(148, 1, 1) == 148
    with pytest.raises(SystemExit):
        fuzz.main(["--entry", "units", "--shard", "3/2"])


def test_jobs_run_the_shards_and_sum_their_counts(tmp_path, capsys):
    """Two worker processes of the units entry: the merged summary counts every
    input once, names both seeds, and each shard is the run of ``--shard I/2``
    alone (the same problems: none; the same count)."""
    merged = tmp_path / "all.json"
    code = fuzz.main(["--entry", "units", "--n", "301", "--seed", "3", "--jobs", "2",
                      "--progress", "0", "--json", str(merged)])
    m = json.loads(merged.read_text())["units"]
    assert code == 0 and m["inputs"] == 301 and m["problems"] == 0
    assert sorted(m["seeds"]) == [3001, 3002]
    assert "301 inputs (2 shards" in capsys.readouterr().out
    one = tmp_path / "one.json"
    assert fuzz.main(["--entry", "units", "--n", "301", "--seed", "3", "--shard", "2/2",
                      "--progress", "0", "--json", str(one)]) == 0
    s = json.loads(one.read_text())["units"]
    assert (s["inputs"], s["seed"]) == (150, 3002)


@pytest.mark.skipif(not hasattr(signal, "SIGHUP"), reason="POSIX signals")
def test_a_second_ctrl_c_after_the_block_prints_no_second_line(monkeypatch, capsys):
    """signals entry (seed 20261217 slice): SIGTERM, then SIGINT 0.6 ms later,
    landing once ``interrupts()`` had restored Python's own SIGINT handler: the
    KeyboardInterrupt it raised was caught by ``run`` and printed a second
    ``viscoimpact: interrupted``.  One line, the status of the first signal."""
    from viscoimpact import _files
    from viscoimpact.cli import _common

    real_restore = _files._restore

    def restore_then_ctrl_c(saved):
        real_restore(saved)
        signal.raise_signal(signal.SIGINT)      # Python's handler: KeyboardInterrupt

    def command(args, out):
        os.kill(os.getpid(), signal.SIGTERM)
        for _ in range(10 ** 6):                 # the handler raises in here
            pass
        return 0

    def build_parser():
        import argparse
        p = argparse.ArgumentParser()
        p.set_defaults(func=command)
        return p

    monkeypatch.setattr(_files, "_restore", restore_then_ctrl_c)
    code = _common.run(build_parser, [])
    err = capsys.readouterr().err
    assert (code, err) == (143, "viscoimpact: interrupted\n")


def test_the_result_is_flushed_before_the_handlers_are_restored(monkeypatch):
    """signals entry, seed 152002, input 501: SIGTERM after ``interrupts()`` had
    restored the default handler killed the command with its CSV in place and
    its printed result still in the buffer of the redirected stdout."""
    import io
    from viscoimpact import _files
    from viscoimpact.cli import _common

    class Buffered(io.StringIO):
        flushed = False

        def flush(self):
            Buffered.flushed = True

    seen = []
    real_restore = _files._restore

    def restore(saved):
        seen.append(Buffered.flushed)
        real_restore(saved)

    def command(args, out):
        print("result", file=out)
        return 0

    def build_parser():
        import argparse
        p = argparse.ArgumentParser()
        p.set_defaults(func=lambda args, out: command(args, sys.stdout))
        return p

    monkeypatch.setattr(_files, "_restore", restore)
    monkeypatch.setattr(sys, "stdout", Buffered())
    assert _common.run(build_parser, []) == 0
    assert seen == [True]


def test_the_fit_entry_draws_every_option_of_issue_16():
    """The fit entry (its CI slice above runs 40 of these lines) gives every
    option of issue 16 -- and, with --rig, those of raw recordings -- valid and
    invalid values; an MCMC never runs the default 600 steps (see fuzz_lab)."""
    import random
    lab = fuzz._fuzz_lab()
    r = random.Random(1)
    seen, mcmc_without_steps = set(), 0
    for _ in range(3000):
        opts = [["--m", "0.1"], ["--v0", "1.0"], ["--model", "kelvin-voigt"]]
        lab.fit16_options(r, opts, r.random() < 0.3)
        seen |= {o[0] for o in opts}
        mcmc_without_steps += ["--interval", "mcmc"] in opts and not any(
            o[0] == "--steps" for o in opts)
    assert set(lab.FIT16_OPTIONS) | set(lab.RIG_OPTIONS) <= seen
    assert mcmc_without_steps == 0


def test_a_sweep_killed_after_it_finished_is_not_a_problem(tmp_path):
    """signals, seed 158002, input 11308: a SIGTERM after sweep(out=DIR) had
    returned and its interrupts() block had restored the default action killed
    the child (allowed: the work is complete), but a sweep prints nothing, so
    the harness, which took a printed result for the sign of a finished
    command, reported "stopped by signal 15 part way".  Its seven complete
    outputs are that sign; with fewer it is still a problem."""
    import numpy as np
    fuzz.entry("signals")
    edges = sys.modules["fuzz_edges"]
    out = tmp_path / "out"
    out.mkdir()
    names = [f"q{i}.npy" for i in range(7)]
    for name in names:
        np.save(out / name, np.zeros((edges.SWEEP[0], 1, edges.SWEEP[1])))
    outs = {"out": ("sweep", None)}
    killed = ("signal", int(signal.SIGTERM))
    assert edges.check_interrupted("sweep", killed, [signal.SIGTERM, signal.SIGINT], "", "",
                                   str(tmp_path), outs, {}, False) is None
    for name in names[3:]:
        (out / name).unlink()
    assert edges.check_interrupted("sweep", killed, [signal.SIGTERM, signal.SIGINT], "", "",
                                   str(tmp_path), outs, {}, False) is not None
