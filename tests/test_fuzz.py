"""A seeded slice of the fuzzing harness (fuzz/fuzz_inputs.py) in CI, and the
regression tests of the bugs it found.

The full runs (>= 1e5 inputs per entry point) are made on demand:
``python3 fuzz/fuzz_inputs.py --entry all --n 100000``.
"""

import importlib.util
import pathlib

import pytest

from viscoimpact import cli

_spec = importlib.util.spec_from_file_location(
    "fuzz_inputs", pathlib.Path(__file__).resolve().parents[1] / "fuzz" / "fuzz_inputs.py")
fuzz = importlib.util.module_from_spec(_spec)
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
        cli._quantity(text, "m", "kg")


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
