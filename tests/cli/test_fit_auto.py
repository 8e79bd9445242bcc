"""``viscoimpact fit --model auto`` and the parameter options (issue 16, item 4).

The traces are made here from the library's own models (:mod:`viscoimpact.identify.
recovery` truths: a standard solid and a Hunt--Crossley layer under a 100 g
impactor dropped from 50 mm, 50 kHz, white noise of 0.5 % of the peak force),
written as CSV files and read back by the command line exactly as a user's trace.
The seeds are fixed: for these seeds the 95 % intervals cover the truth (the
coverage over many replicates is the study of benchmarks/study_identification.py).
Few models per call where the point is the command line (a fit costs ~1 s).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

from viscoimpact import cli
from viscoimpact.identify import recovery
from viscoimpact.lab.synthesis import synthesize_trace

M, H0, RATE = 0.1, 0.05, 50e3
KEYS = {"model", "params", "aicc", "bic", "redchi", "weight"}


def write_trace(path, family, seed, h0=H0):
    """A CSV trace (time [s], force [N]) of ``family``'s true model; returns the truth."""
    mdl, truth = recovery.truth_model(family)
    t, F = synthesize_trace(mdl, M, h0=h0, rate=RATE, pre=1e-3, post=0.5e-3,
                            t_impact=1e-3 + 0.37 / RATE)
    rng = np.random.default_rng(seed)
    s = F + 5e-3 * F.max() * rng.standard_normal(t.size)
    np.savetxt(path, np.c_[t, s], delimiter=",", header="t,F", comments="")
    return truth


@pytest.fixture(scope="module")
def traces(tmp_path_factory):
    d = tmp_path_factory.mktemp("fit_traces")
    out = {}
    for family in ("standard-solid", "hunt-crossley"):
        p = d / f"{family}.csv"
        out[family] = (p, write_trace(p, family, seed=0))
    return out


def run(capsys, argv):
    rc = cli.main([str(a) for a in argv])
    o = capsys.readouterr()
    return rc, o.out, o.err


def run_json(capsys, argv):
    rc, out, err = run(capsys, [*argv, "--json"])
    assert rc == 0, err
    return json.loads(out)


def _covers(obj, truth):
    return {k: obj["intervals"][k][0] <= v <= obj["intervals"][k][1] for k, v in truth.items()}


# ---------------------------------------------------------------------------
# --model auto
# ---------------------------------------------------------------------------
def test_auto_ranks_the_standard_solid_first_with_intervals_that_cover_it(traces, capsys):
    """Every family fitted; the standard solid (or a family containing it: qlv with
    n = 1) ranks first; the JSON has the ranking and the intervals of every fitted
    parameter, with the method and the level stated."""
    path, truth = traces["standard-solid"]
    o = run_json(capsys, ["fit", path, "--m", M, "--h0", H0, "--model", "auto"])
    from viscoimpact.identify import FAMILIES, contains
    assert o["mode"] == "auto" and o["models"] == list(FAMILIES)
    names = [r["model"] for r in o["ranking"]]
    assert sorted(names + list(o["failed"])) == sorted(FAMILIES)
    top = names[0]
    assert top == "standard-solid" or contains(top, "standard-solid"), names
    assert o["best"] == "standard-solid", o["reason"]       # named: the simplest that fits
    for r in o["ranking"]:
        assert KEYS <= set(r) and isinstance(r["params"], dict)
    # best first by the criterion named (default aicc_ar: the AR likelihood's AICc)
    assert o["criterion"] == "aicc_ar"
    crit = [r[o["criterion"]] for r in o["ranking"]]
    assert crit == sorted(crit)
    assert [r["delta"] for r in o["ranking"]] == pytest.approx([c - crit[0] for c in crit])
    assert sum(r["weight"] for r in o["ranking"]) == pytest.approx(1.0)
    kv = o["ranking"][names.index("kelvin-voigt")]
    assert kv["delta"] > 10 and kv["weight"] < 1e-3
    # intervals: every fitted parameter of the model named, at 95 %, by a named method
    assert set(o["intervals"]) == {"k0", "rho", "tau", "shift[0]"}
    assert all(len(v) == 2 and v[0] < v[1] for v in o["intervals"].values())
    assert o["level"] == 0.95 and o["interval_method"].startswith("covariance (sandwich")
    assert all(_covers(o, truth).values()), (o["intervals"], truth)
    assert o["fit"]["family"] == "standard-solid" and o["fixed"] == {}
    assert o["linearity_verdict"].startswith("not tested: one trace")
    assert o["v0"][0]["route"] == "drop height (--h0)"
    assert o["v0"][0]["v0"] == pytest.approx((2 * 9.80665 * H0) ** 0.5, rel=1e-12)
    assert "reason" in o and "lowest AICc" in o["reason"] or "nested" in o["reason"]


def test_a_list_of_models_finds_the_hunt_crossley_layer(traces, capsys):
    path, truth = traces["hunt-crossley"]
    o = run_json(capsys, ["fit", path, "--m", M, "--v0", "0.99027", "--model",
                          "standard-solid, hertz,hunt-crossley"])
    assert o["mode"] == "list" and o["models"] == ["standard-solid", "hertz", "hunt-crossley"]
    assert o["ranking"][0]["model"] == "hunt-crossley" == o["best"]
    assert o["ranking"][0]["weight"] > 0.99
    assert set(o["intervals"]) == {"K", "c", "n", "shift[0]"}
    assert all(_covers(o, truth).values()), (o["intervals"], truth)
    # K and n: the combination the data fix is named
    assert any({"K", "n"} <= set(c["params"]) for c in o["combinations"]), o["combinations"]


def test_text_output_of_a_selection_in_a_window(traces, capsys):
    """--window keeps the samples between T0 and T1 of the file (0.3-2.0 ms: the
    contact from 1.0 to 1.6 ms and a baseline before it)."""
    path, _ = traces["standard-solid"]
    rc, out, err = run(capsys, ["fit", path, "--m", M, "--h0", H0, "--model",
                                "maxwell,standard-solid", "--window", "0.3 ms", "2.0 ms"])
    assert rc == 0, err
    assert "Model selection by AICc" in out and "| standard-solid |" in out
    assert "best: standard-solid" in out and "[[Best model: standard-solid]]" in out
    assert "[[Intervals]] (0.95 confidence, covariance" in out


# ---------------------------------------------------------------------------
# --fix, --bounds, --start, --interval, --level
# ---------------------------------------------------------------------------
def test_fix_holds_the_value_and_leaves_it_out_of_the_intervals(traces, capsys):
    path, truth = traces["standard-solid"]
    o = run_json(capsys, ["fit", path, "--m", M, "--h0", H0, "--model", "standard-solid",
                          "--fix", "tau=0.35 ms", "--start", "k0=3 MN/m"])
    assert o["fit"]["params"]["tau"] == 3.5e-4           # "0.35 ms" converted, not fitted
    assert o["fixed"] == {"tau": 3.5e-4}
    assert "tau" not in o["intervals"] and "tau" not in o["fit"]["stderr"] or \
        o["fit"]["stderr"]["tau"] is None
    assert set(o["intervals"]) == {"k0", "rho", "shift[0]"}
    assert o["ranking"][0]["nvarys"] == 3
    assert o["fit"]["init"]["k0"] == 3e6
    # the truth is tau = 0.35 ms: k0 and rho still covered
    assert _covers(o, {"k0": truth["k0"], "rho": truth["rho"]}) == {"k0": True, "rho": True}


def test_bounds_are_respected_and_a_bound_hit_is_flagged(traces, capsys):
    path, truth = traces["standard-solid"]
    o = run_json(capsys, ["fit", path, "--m", M, "--h0", H0, "--model", "standard-solid",
                          "--bounds", "k0=1e6:2.9e6", "--bounds", "tau=0.1 ms:1 ms"])
    k0 = o["fit"]["params"]["k0"]
    assert 1e6 <= k0 <= 2.9e6 and k0 == pytest.approx(2.9e6, rel=0.02)   # truth 3e6 outside
    assert o["bounds"]["k0"] == [1e6, 2.9e6] and o["bounds"]["tau"] == [1e-4, 1e-3]
    assert any(f.startswith("at upper bound") for f in o["flags"]["k0"]), o["flags"]
    assert o["intervals"]["k0"][1] <= 2.9e6
    assert any("k0: at upper bound" in f for f in o["ranking"][0]["flags"])


def test_fix_applies_to_the_models_that_have_the_parameter(traces, capsys):
    """With several models, --fix n=3 holds n of Hunt-Crossley (and Hertz); the linear
    model has no n and is fitted as usual.  (``--ringing off``: the ringing is not the
    point here, and its fits of a Hunt-Crossley trace took ~50 s of the suite's numpy
    path; the ringing with --fix is in test_ringing.py.)"""
    path, _ = traces["hunt-crossley"]
    o = run_json(capsys, ["fit", path, "--m", M, "--h0", H0, "--model",
                          "hunt-crossley,kelvin-voigt", "--fix", "n=3", "--ringing", "off"])
    rows = {r["model"]: r for r in o["ranking"]}
    assert rows["hunt-crossley"]["params"]["n"] == 3.0 and rows["hunt-crossley"]["nvarys"] == 3
    # k, b and the time shift
    kv = rows["kelvin-voigt"]
    assert kv["nvarys"] == 3 and not kv["ringing"] and "n" not in kv["params"]
    assert o["best"] == "hunt-crossley" and "n" not in o["intervals"]


def test_profile_intervals_at_another_level(traces, capsys):
    path, truth = traces["standard-solid"]
    o = run_json(capsys, ["fit", path, "--m", M, "--h0", H0, "--model", "standard-solid",
                          "--interval", "profile", "--level", "0.9"])
    assert o["interval_method"].startswith("profile likelihood") and o["level"] == 0.9
    assert set(o["intervals"]) == {"k0", "rho", "tau", "shift[0]"}
    assert all(_covers(o, truth).values()), (o["intervals"], truth)


def test_bootstrap_intervals_with_a_seed_are_reproducible(traces, capsys):
    path, truth = traces["standard-solid"]
    argv = ["fit", path, "--m", M, "--h0", H0, "--model", "maxwell", "--interval",
            "bootstrap", "--n-boot", "12", "--seed", "3"]
    a = run_json(capsys, argv)
    b = run_json(capsys, argv)
    assert a["interval_method"].startswith("sieve bootstrap (12 refits")
    assert a["intervals"] == b["intervals"]
    assert set(a["intervals"]) == {"k", "b", "shift[0]"}


def test_bootstrap_with_full_refits(traces, capsys):
    """--refit full: every sample refitted by the whole fit; the intervals are
    never narrower than the covariance's."""
    path, _ = traces["standard-solid"]
    base = ["fit", path, "--m", M, "--h0", H0, "--model", "maxwell"]
    cov = run_json(capsys, base)
    a = run_json(capsys, base + ["--interval", "bootstrap", "--n-boot", "10", "--seed", "3",
                                 "--refit", "full"])
    assert a["interval_method"].startswith("sieve bootstrap (10 refits, each by the whole fit")
    for k, (lo, hi) in cov["intervals"].items():
        tol = 1e-9 * (hi - lo)
        assert a["intervals"][k][0] <= lo + tol and a["intervals"][k][1] >= hi - tol, k


# ---------------------------------------------------------------------------
# raw recordings with --rig
# ---------------------------------------------------------------------------
def test_rig_fits_an_lvm_recording_with_v0_from_the_record(tmp_path, capsys):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "lab"))
    from lab_scenarios import RIG_TOML, scenario, write
    (tmp_path / "rig.toml").write_text(RIG_TOML)
    rec, tr, model = scenario(1)                  # a standard solid, ringing, a spike
    path = tmp_path / "drop_01.lvm"
    write(rec, path, "lvm")
    o = run_json(capsys, ["fit", path, "--rig", tmp_path / "rig.toml", "--model",
                          "standard-solid,kelvin-voigt"])
    v = o["v0"][0]
    assert v["route"] in ("impulse_force", "free_fall") and v["v0_sd"] > 0
    assert v["v0"] == pytest.approx(tr.v0, rel=0.01)
    assert o["best"] == o["ranking"][0]["model"] == "standard-solid"
    truth = {"k0": model.k0, "rho": model.kinf / model.k0, "tau": model.tau}
    assert all(_covers(o, truth).values()), (o["intervals"], truth)
    # the record's v0 uncertainty is carried into the intervals, and said so
    vp = o["v0_propagated"]
    assert vp["sd"] == {"trace 0": pytest.approx(v["v0_sd"])}
    assert "v0 uncertainty propagated" in o["interval_method"]
    assert set(vp["share"]) == set(o["intervals"]) and all(0 <= f < 1 for f in
                                                            vp["share"].values())
    # --window: the first contact only, the same fit
    c0 = tr.contacts[0]
    w = run_json(capsys, ["fit", path, "--rig", tmp_path / "rig.toml", "--model",
                          "standard-solid", "--window", c0.start - 2e-3, c0.end + 2e-3])
    assert w["fit"]["params"]["k0"] == pytest.approx(o["fit"]["params"]["k0"], rel=0.02)
    # --covariance hac: the Newey-West intervals, stated
    h = run_json(capsys, ["fit", path, "--rig", tmp_path / "rig.toml", "--model",
                          "standard-solid", "--covariance", "hac"])
    assert h["interval_method"].startswith("covariance (HAC Newey-West")
    assert h["intervals"]["k0"] != o["intervals"]["k0"]
    # options of a plain trace do not apply to a recording
    rc, out, err = run(capsys, ["fit", path, "--rig", tmp_path / "rig.toml", "--polarity", "-1"])
    assert rc == 2 and err.count("\n") == 1 and "--polarity does not apply with --rig" in err


# ---------------------------------------------------------------------------
# errors: one line, exit status 2, before any fit
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("extra,match", [
    (["--model", "hertz", "--fix", "x=3"],
     "--fix x=3: unknown parameter 'x'; the parameters of hertz are K, n"),
    (["--model", "auto", "--bounds", "q=1:2"],
     "unknown parameter 'q'; the parameters of the models are kelvin-voigt: k, b;"),
    (["--model", "standard-solid", "--bounds", "k0=3e6"], "expected NAME=LO:HI"),
    (["--model", "standard-solid", "--bounds", "k0=3e6:1e6"], "LO must be below HI"),
    (["--model", "standard-solid", "--fix", "tau"], "--fix: expected NAME=VALUE"),
    (["--model", "standard-solid", "--fix", "tau=3 N/m"], "tau: expected a time (s)"),
    (["--model", "standard-solid", "--fix", "tau=1e-4", "--bounds", "tau=1e-5:1e-3"],
     "tau is fixed (--fix) and given to --bounds"),
    (["--model", "standard-solid", "--start", "tau=1", "--bounds", "tau=1e-5:1e-3"],
     "--start tau=1.0 is outside its --bounds"),
    (["--model", "spring"], "--model: unknown model 'spring'"),
    (["--model", "hertz,,qlv"], "expected 'auto', a model or a comma-separated list"),
    (["--model", "hertz,hertz"], "hertz is given twice"),
    (["--level", "1.5"], "--level must be a confidence level between 0 and 1"),
    (["--n-boot", "20"], "--n-boot applies to --interval bootstrap only"),
    (["--window", "0.002", "0.001"], "--window: T0 must be before T1"),
    (["--window", "5", "6"], "--window 5.0 6.0 s keeps 0 samples of the trace (it spans 0 to"),
    (["--interval", "jackknife"], "invalid choice: 'jackknife'"),
    (["--model", "hertz", "--g0-candidates"], "--g0-candidates applies to several models"),
    (["--seed", "1"], "--seed applies to --interval bootstrap or mcmc only"),
    (["--refit", "full"], "--refit applies to --interval bootstrap only"),
    (["--interval", "bootstrap", "--refit", "all"], "invalid choice: 'all'"),
    (["--filter", "CFC1000"], "--filter needs --rig RIG.toml"),
    (["--bounce", "1"], "--bounce needs --rig RIG.toml"),
])
def test_bad_options_are_one_line_errors(traces, capsys, monkeypatch, extra, match):
    from viscoimpact import identify

    def no_fit(*a, **k):                     # the checks come before any fit
        raise AssertionError("a fit was made")
    monkeypatch.setattr(identify, "fit", no_fit)
    monkeypatch.setattr(identify, "select", no_fit)
    path, _ = traces["standard-solid"]
    rc, out, err = run(capsys, ["fit", path, "--m", M, "--h0", H0, *extra])
    assert rc == 2 and out == "" and err.count("\n") == 1, err
    assert err.startswith("viscoimpact: error: ") and match in err, err
    assert "Traceback" not in err


def test_missing_velocity_and_missing_file_are_one_line_errors(traces, capsys, tmp_path):
    path, _ = traces["standard-solid"]
    rc, out, err = run(capsys, ["fit", path, "--m", M, "--model", "auto"])
    assert rc == 2 and err.count("\n") == 1 and "--v0 --h0 is required" in err
    rc, out, err = run(capsys, ["fit", tmp_path / "nope.csv", "--m", M, "--v0", 1,
                                "--model", "auto"])
    assert rc == 2 and err.count("\n") == 1 and "nope.csv" in err
    rc, out, err = run(capsys, ["fit", path, "--rig", tmp_path / "no_rig.toml"])
    assert rc == 2 and err.count("\n") == 1 and "no_rig.toml" in err


# ---------------------------------------------------------------------------
# --ringing
# ---------------------------------------------------------------------------
def test_ringing_option_fits_the_sensor_mode_and_says_so(tmp_path, capsys):
    """A Hunt-Crossley trace with a damped 3.2 kHz mode from the contact start (3 %
    of the peak force, the level of real records) plus white noise: --ringing auto
    (the default) keeps the ringing, reports its parameters and intervals and
    why; --ringing off fits without it; the interval of n covers the truth with
    it, and the fitted frequency is the mode's."""
    mdl, truth = recovery.truth_model("hunt-crossley")
    t_imp = 1e-3 + 0.37 / RATE
    t, F = synthesize_trace(mdl, M, h0=H0, rate=RATE, pre=1e-3, post=0.5e-3, t_impact=t_imp)
    rng = np.random.default_rng(11)
    tau = t - t_imp
    w = 2 * np.pi * 3.2e3
    ring = np.where(tau > 0, 0.03 * F.max() * np.exp(-0.05 * w * np.clip(tau, 0, None))
                    * np.sin(w * tau + 0.8), 0.0)
    s = F + ring + 5e-3 * F.max() * rng.standard_normal(t.size)
    path = tmp_path / "ringing.csv"
    np.savetxt(path, np.c_[t, s], delimiter=",", header="t,F", comments="")
    base = ["fit", path, "--m", M, "--h0", H0, "--model", "hunt-crossley"]
    o = run_json(capsys, base)
    info = o["fit"]["diagnostics"]["ringing"]
    assert info["mode"] == "auto" and info["fitted"], info
    assert 3.0e3 < o["fit"]["params"]["ringing_freq[0]"] < 3.4e3
    assert {"ringing_cos[0]", "ringing_sin[0]", "ringing_freq[0]", "ringing_zeta[0]"} <= \
        set(o["intervals"])
    assert o["intervals"]["n"][0] <= truth["n"] <= o["intervals"]["n"][1]
    off = run_json(capsys, [*base, "--ringing", "off"])
    assert not any(k.startswith("ringing") for k in off["intervals"])
    assert off["fit"]["redchi"] > 3 * o["fit"]["redchi"]
    rc, _, err = run(capsys, [*base, "--ringing", "maybe"])
    assert rc == 2 and "--ringing" in err and "Traceback" not in err
