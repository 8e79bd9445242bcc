"""The command line: JSON equals the library, the table, errors, help, docs.

Runs ``viscoimpact.cli.main(argv)`` in-process (capsys) and once through a
subprocess (``python -m viscoimpact``).
"""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys
from pathlib import Path

import pytest

import viscoimpact as vi
from viscoimpact.cli import main
from viscoimpact.cli._common import quantity

ROOT = Path(__file__).resolve().parents[2]

#: the README's main job: a 100 g impactor dropped from 50 mm on a 0.5 mm
#: cartilage plug of 5 mm diameter
MAIN_JOB = ["simulate", "standard-solid", "--m", "0.1", "--h0", "0.05",
            "--k0", "3e6", "--kinf", "3e5", "--tau", "3.5e-4"]

KEYS = ["duration", "restitution", "max_displacement", "time_of_max_displacement",
        "max_force", "time_of_max_force"]

# (argv after "simulate", the library call giving the same impact)
CASES = {
    "kelvin-voigt": (
        ["kelvin-voigt", "--k", "2e6", "--b", "100", "--m", "0.1", "--v0", "1.0"],
        lambda: vi.impact(vi.KelvinVoigt(2e6, 100.0), 0.1, 1.0)),
    "maxwell": (
        ["maxwell", "--k", "3e6", "--b", "1500", "--m", "0.1", "--h0", "0.05"],
        lambda: vi.impact(vi.Maxwell(3e6, 1500.0), 0.1, h0=0.05, g=vi.STANDARD_GRAVITY)),
    "standard-solid": (
        ["standard-solid", "--k0", "3e6", "--kinf", "3e5", "--tau", "3.5e-4", "--m", "0.1",
         "--v0", "0.7", "--g", "9.81", "--separation", "overlap"],
        lambda: vi.impact(vi.StandardSolid(3e6, 3e5, 3.5e-4), 0.1, 0.7, g=9.81,
                          separation="overlap")),
    "prony": (
        ["prony", "--kinf", "3e5", "--k", "1.5e6", "1.2e6", "--tau", "1e-4", "1e-3",
         "--b", "20", "--m", "0.1", "--h0", "0.1"],
        lambda: vi.impact(vi.Prony(3e5, [1.5e6, 1.2e6], [1e-4, 1e-3], b=20.0), 0.1, h0=0.1,
                          g=vi.STANDARD_GRAVITY)),
}


def run(capsys, argv):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def close(a, b, tol=1e-12):
    if a is None or b is None:
        return a is b
    return math.isclose(a, b, rel_tol=tol, abs_tol=0.0) or a == b


# --- JSON equals the library ------------------------------------------------------

@pytest.mark.parametrize("name", list(CASES))
def test_json_equals_library(capsys, name):
    argv, call = CASES[name]
    code, out, err = run(capsys, ["simulate", *argv, "--json"])
    assert code == 0 and err == ""
    got = json.loads(out)
    want = call()
    for key in KEYS:
        w = float(getattr(want, key))
        assert close(got[key], None if math.isinf(w) else w), key
    assert got["rebound"] is bool(want.rebound)
    inp = got["inputs"]
    assert inp["model"] == name
    assert close(inp["v0"], float(want.v0)) and close(inp["m"], float(want.m))
    assert close(inp["g"], float(want.g))


def test_json_is_one_strict_object_with_null_for_inf(capsys):
    # Maxwell with zeta > 1 never rebounds: duration inf -> null
    code, out, _ = run(capsys, ["simulate", "maxwell", "--m", "0.1", "--v0", "1", "--k", "1e6",
                                "--b", "100", "--json"])
    assert code == 0
    obj = json.loads(out, parse_constant=lambda c: pytest.fail(f"non-JSON constant {c}"))
    assert isinstance(obj, dict)
    assert set(KEYS + ["rebound", "inputs"]) <= set(obj)
    assert obj["duration"] is None and obj["time_of_max_displacement"] is None
    assert obj["restitution"] == 0.0 and obj["rebound"] is False
    assert obj["inputs"]["derived"]["zeta"] == pytest.approx(math.sqrt(1e5) / 200)


def test_gravity_defaults(capsys):
    # --h0: standard gravity (a drop test); --v0: free collision
    _, out, _ = run(capsys, [*MAIN_JOB, "--json"])
    inp = json.loads(out)["inputs"]
    assert inp["g"] == vi.STANDARD_GRAVITY and inp["h0"] == 0.05
    assert inp["v0"] == pytest.approx(math.sqrt(2 * vi.STANDARD_GRAVITY * 0.05))
    _, out, _ = run(capsys, ["simulate", "kelvin-voigt", "--m", "0.1", "--v0", "1", "--k", "2e6",
                             "--b", "100", "--json"])
    inp = json.loads(out)["inputs"]
    assert inp["g"] == 0.0 and inp["h0"] is None


# --- the table --------------------------------------------------------------------

def test_table_main_job(capsys):
    code, out, err = run(capsys, MAIN_JOB)
    assert code == 0 and err == ""
    for text in ("contact duration", "coefficient of restitution", "maximum displacement",
                 "time of max displacement", "maximum force", "time of max force",
                 "rebound", " ms", " mm", " N", "9.80665", "default for --h0", "Lambda",
                 "standard-solid", "k0", "kinf", "tau"):
        assert text in out, text
    r = vi.impact(vi.StandardSolid(3e6, 3e5, 3.5e-4), 0.1, h0=0.05, g=vi.STANDARD_GRAVITY)
    assert f"{float(r.max_force):.4g} N" in out
    assert f"{float(r.duration) * 1e3:.4g} ms" in out
    assert f"{float(r.max_displacement) * 1e3:.4g} mm" in out
    # physically sensible for a 0.5 mm plug of 5 mm diameter (docs, README)
    area = math.pi * 2.5e-3 ** 2
    assert 0.3 < float(r.max_displacement) / 0.5e-3 < 0.6        # peak strain
    assert 15e6 < float(r.max_force) / area < 30e6               # peak stress [Pa]
    assert 0.3e-3 < float(r.duration) < 3e-3
    assert 0.3 < float(r.restitution) < 0.7


def test_table_damping_ratio_and_no_rebound(capsys):
    _, out, _ = run(capsys, ["simulate", "kelvin-voigt", "--m", "0.1", "--v0", "1", "--k", "2e6",
                             "--b", "100"])
    assert "eta" in out and f"{100 / (2 * math.sqrt(2e6 * 0.1)):.6g}" in out
    assert "free collision" in out
    _, out, _ = run(capsys, ["simulate", "maxwell", "--m", "0.1", "--v0", "1", "--k", "1e6",
                             "--b", "100"])
    assert "zeta" in out and "no rebound" in out and "inf" in out


def test_readme_shows_the_actual_output(capsys):
    readme = (ROOT / "README.md")
    if not readme.exists():
        pytest.skip("README.md not available")
    text = readme.read_text()
    _, out, _ = run(capsys, MAIN_JOB)
    assert out.strip() in text, "README's sample output differs from the CLI's"


# --- errors -----------------------------------------------------------------------

KV = ["simulate", "kelvin-voigt", "--k", "2e6", "--b", "100"]
SLS = ["simulate", "standard-solid", "--m", "0.1", "--v0", "1"]
PRONY = ["simulate", "prony", "--m", "0.1", "--v0", "1", "--kinf", "1e5"]

BAD = [
    (KV + ["--m", "-1", "--v0", "1"], "m"),
    (KV + ["--m", "-1e-3", "--v0", "1"], "m"),
    (KV + ["--m", "abc", "--v0", "1"], "m"),
    (KV + ["--m", "25 mm", "--v0", "1"], "--m"),   # wrong dimension
    (KV + ["--m", "nan", "--v0", "1"], "m"),
    (KV + ["--m", "0.1", "--v0", "0"], "v0"),
    (KV + ["--m", "0.1", "--h0", "-0.05"], "h0"),
    (KV + ["--m", "0.1", "--h0", "0.05", "--g", "0"], "g"),
    (KV + ["--m", "0.1", "--v0", "1", "--g", "-9.8"], "g"),
    (KV + ["--v0", "1"], "--m"),
    (KV + ["--m", "0.1"], "--v0"),
    (KV + ["--m", "0.1", "--v0", "1", "--h0", "0.05"], "--h0"),
    (["simulate", "kelvin-voigt", "--b", "100", "--m", "0.1", "--v0", "1"], "--k"),
    (["simulate", "maxwell", "--k", "1e6", "--b", "0", "--m", "0.1", "--v0", "1"], "b"),
    (SLS + ["--k0", "1e6", "--kinf", "2e6", "--tau", "1e-3"], "kinf"),
    (SLS + ["--k0", "1e6", "--kinf", "1e6", "--tau", "1e-3"], "kinf"),
    (SLS + ["--k0", "1e6", "--kinf", "1e5", "--tau", "x"], "tau"),
    (PRONY + ["--k", "1e6", "2e6", "--tau", "1e-3"], "tau"),
    (PRONY + ["--k", "1e6", "-2e6", "--tau", "1e-3", "1e-3"], "k[1]"),
    (KV + ["--m", "0.1", "--v0", "1", "--separation", "sideways"], "--separation"),
    (["simulate", "no-such-model"], "MODEL"),
    (["simulate"], "MODEL"),
    ([], "COMMAND"),
    (["frobnicate"], "COMMAND"),
]


@pytest.mark.parametrize("argv, name", BAD, ids=[" ".join(a[1:]) or "empty" for a, _ in BAD])
def test_bad_input_one_line_exit_2(capsys, argv, name):
    code, out, err = run(capsys, argv)
    assert code == 2
    assert out == ""
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("viscoimpact: error: ")
    assert "Traceback" not in err
    assert re.search(rf"(?<![\w-]){re.escape(name)}(?![\w])", lines[0]), (name, lines[0])


def test_verbose_shows_traceback(capsys):
    argv = SLS + ["--k0", "1e6", "--kinf", "2e6", "--tau", "1e-3"]
    code, _, err = run(capsys, argv + ["--verbose"])
    assert code == 2
    assert "Traceback (most recent call last)" in err and "ValueError" in err
    assert err.rstrip().splitlines()[-1].startswith("viscoimpact: error: kinf")
    code, _, err = run(capsys, ["--verbose", *argv])      # before the command, too
    assert code == 2 and "Traceback" in err


def test_internal_error_is_one_line_exit_1(capsys, monkeypatch):
    from viscoimpact.cli import simulate

    def boom(*a, **k):
        raise KeyError("boom")   # RuntimeError is the library's "outside the domain": exit 2
    monkeypatch.setattr(simulate, "impact", boom)
    code, _, err = run(capsys, MAIN_JOB)
    assert code == 1 and len(err.splitlines()) == 1 and "internal error" in err


def testquantity():
    assert quantity("0.1", "m", "kg") == 0.1
    assert quantity(" 1e-3 ", "tau", "s") == 1e-3
    assert quantity(2, "k", "N/m") == 2.0
    with pytest.raises(ValueError, match=r"^m must be a number in kg, got 'abc'$"):
        quantity("abc", "m", "kg")
    assert quantity("100 g", "m", "kg") == pytest.approx(0.1)   # pint (units extra)
    with pytest.raises(ValueError, match="finite"):
        quantity("inf", "m", "kg")


# --- help -------------------------------------------------------------------------

@pytest.mark.parametrize("model", list(CASES))
def test_help_has_units_and_example(capsys, model):
    code, out, _ = run(capsys, ["simulate", model, "--help"])
    assert code == 0
    for unit in ("[kg]", "[m/s]", "[m]", "[m/s^2]", "[N/m]"):
        assert unit in out
    assert f"viscoimpact simulate {model} --m 0.1 --h0 0.05" in out
    assert "9.80665" in out and "null" in out
    # the worked example in the help runs
    example = next(line.split(None, 1)[1] for line in out.splitlines()
                   if line.strip().startswith("viscoimpact simulate"))
    assert run(capsys, example.split())[0] == 0


def test_top_level_help_and_version(capsys):
    code, out, _ = run(capsys, ["--help"])
    assert code == 0 and "simulate" in out
    code, out, _ = run(capsys, ["--version"])
    assert code == 0 and vi.__version__ in out


# --- python -m viscoimpact --------------------------------------------------------

def test_python_m_subprocess():
    p = subprocess.run([sys.executable, "-m", "viscoimpact", *MAIN_JOB, "--json"],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    got = json.loads(p.stdout)
    want = vi.impact(vi.StandardSolid(3e6, 3e5, 3.5e-4), 0.1, h0=0.05, g=vi.STANDARD_GRAVITY)
    for key in KEYS:
        assert close(got[key], float(getattr(want, key))), key
    p = subprocess.run([sys.executable, "-m", "viscoimpact", "simulate", "maxwell", "--m", "abc"],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and len(p.stderr.splitlines()) == 1
    assert p.stderr.startswith("viscoimpact: error: ") and "Traceback" not in p.stderr


# --- README and CI stay in step -----------------------------------------------------

def _quick_start_commands():
    readme = ROOT / "README.md"
    if not readme.exists():
        pytest.skip("README.md not available")
    text = readme.read_text()
    section = text.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```(?:sh|bash)\n(.*?)```", section, re.S)
    return [line.strip() for b in blocks for line in b.splitlines()
            if line.strip() and not line.strip().startswith("#")]


def test_readme_quick_start_has_two_commands_and_ci_runs_them():
    cmds = _quick_start_commands()
    assert len(cmds) == 2, cmds
    assert cmds[0].startswith("python3 -m venv .venv") and "viscoimpact simulate" in cmds[0]
    assert cmds[1] == ("python3 -m venv .venv && .venv/bin/pip install -q -e '.[test]' "
                       "&& .venv/bin/python -m pytest -q -n auto")
    ci = ROOT / ".ci" / "run"
    if not ci.exists():
        pytest.skip(".ci/run not available")
    lines = [line.strip() for line in ci.read_text().splitlines()]
    assert cmds[1] in lines, "the README's test command must appear verbatim in .ci/run"
    assert cmds[0] in lines, "the README's main job must appear verbatim in .ci/run"
    # and the main job in the README is the one tested above
    assert " ".join(MAIN_JOB) in cmds[0]


# --- issue 14: finite valid input never prints inf/NaN; bounded --points; --alpha ------
def _one_line_error(code, out, err):
    assert code == 2 and out == "", (code, out, err)
    lines = err.strip("\n").split("\n")
    assert len(lines) == 1 and lines[0].startswith("viscoimpact: error:"), err
    return lines[0]


@pytest.mark.parametrize("json_flag", [[], ["--json"]])
def test_result_out_of_the_double_range_is_a_one_line_error(capsys, json_flag):
    """`simulate ... --v0 1e308` printed F_M = inf (JSON null) with exit 0."""
    line = _one_line_error(*run(capsys, ["simulate", "kelvin-voigt", "--m", "0.1", "--v0",
                                         "1e308", "--k", "2e6", "--b", "100", *json_flag]))
    assert "max_force" in line or "F_M" in line
    assert "range" in line and "v0=1e+308" in line


def test_the_command_line_refuses_an_infinite_result_of_the_library(capsys, monkeypatch):
    """The command line's own guard, whatever the library returns: an infinite
    F_M (or NaN anywhere) is an error naming it and the inputs, not a value."""
    from viscoimpact.cli import simulate
    real = simulate.impact

    def overflowing(*a, **k):
        res = real(*a, **k)
        res.max_force = res.max_force * math.inf
        return res
    monkeypatch.setattr(simulate, "impact", overflowing)
    line = _one_line_error(*run(capsys, ["simulate", *CASES["kelvin-voigt"][0], "--json"]))
    assert "maximum force F_M is inf" in line and "k=2e+06, b=100, m=0.1, v0=1" in line


def test_documented_infinities_are_still_results(capsys):
    """No rebound: t_c = inf (JSON null) stays a result, exit 0."""
    code, out, err = run(capsys, ["simulate", "maxwell", "--k", "1e5", "--b", "20", "--m",
                                  "0.1", "--v0", "1", "--json"])
    d = json.loads(out)
    assert code == 0 and d["rebound"] is False and d["duration"] is None
    assert d["restitution"] == 0.0 and math.isfinite(d["max_force"])


def test_a_derived_quantity_that_overflows_is_a_one_line_error(capsys):
    """v0 = 5e-324 m/s: epsilon0 = g/(omega0 v0) was printed as inf."""
    line = _one_line_error(*run(capsys, ["simulate", "kelvin-voigt", "--m", "0.1", "--v0",
                                         "5e-324", "--k", "1e5", "--b", "20", "--g", "9.81"]))
    assert "epsilon0" in line and "range" in line


def test_a_huge_drop_height_is_shown_in_metres_not_as_inf_mm(capsys):
    code, out, err = run(capsys, ["simulate", "kelvin-voigt", "--m", "0.1", "--h0", "1e308",
                                  "--k", "1e5", "--b", "20"])
    assert code == 0
    row = next(line for line in out.splitlines() if line.strip().startswith("h0"))
    assert row.split()[1:3] == ["1e+308", "m"]
    assert not re.search(r"(?<![a-z])(inf|nan)\b", out.split("results")[0])


@pytest.mark.parametrize("points,match", [
    ("1000000000000", "between 2 and 1,000,000"), ("1000001", "between 2 and 1,000,000"),
    ("1", "between 2 and 1,000,000"), ("-5", "between 2 and 1,000,000"),
    ("1" + "0" * 400, "(401 digits)"), ("1" + "0" * 5000, "(5001 characters)"),
    ("1e3", "whole number"), ("nan", "whole number")])
def test_points_is_bounded(capsys, points, match):
    """`--points 1000000000000` was 'internal error: MemoryError' (exit 1),
    `--points 100000000 --csv` ran for minutes."""
    line = _one_line_error(*run(capsys, [*MAIN_JOB, "--csv", "/dev/null", "--points", points]))
    assert match in line and len(line) < 300


def test_points_up_to_the_bound_are_accepted():
    from viscoimpact.cli import build_parser
    args = build_parser().parse_args([*MAIN_JOB, "--points", "1000000"])
    assert args.points == 1_000_000


@pytest.mark.parametrize("extra,match", [
    (["--alpha", "2"], "give --linearity too"),
    (["--alpha", "0.05"], "give --linearity too"),
    (["--linearity", "--alpha", "2"], "between 0 and 1"),
    (["--linearity", "--alpha", "0"], "between 0 and 1"),
    (["--linearity", "--alpha", "1"], "between 0 and 1"),
    (["--linearity", "--alpha", "-0.5"], "between 0 and 1")])
def test_fit_alpha_needs_linearity_and_a_level_in_0_1(capsys, extra, match):
    """`fit --alpha 2` without --linearity was accepted (and ignored)."""
    line = _one_line_error(*run(capsys, ["fit", "a.csv", "b.csv", "--m", "0.1", "--v0", "1",
                                         *extra]))
    assert match in line and "--alpha" in line
