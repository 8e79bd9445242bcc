"""Issue 16: model selection, intervals that hold with correlated residuals,
flags, and repeats against heights in the linearity test."""

import json
import math

import numpy as np
import pytest

import viscoimpact as vi
from viscoimpact import identify as idf
from viscoimpact.identify import diagnostics, recovery
from viscoimpact.lab.analysis import analyze_trace
from viscoimpact.lab.synthesis import synthesize_trace
from viscoimpact.models import nonlinear as nl

M = 0.1
LINEAR = ["kelvin-voigt", "maxwell", "standard-solid"]


def _trace(model, h0, seed, noise=2.0):
    t, s = synthesize_trace(model, M, h0=h0, noise=noise, seed=seed,
                            t_impact=1.5e-3 + (0.13 + 0.31 * seed % 1) / 50e3)
    return analyze_trace(t, s, "force", M, h0=h0)


# ---------------------------------------------------------------------------
# residual diagnostics against known processes
# ---------------------------------------------------------------------------
def test_ar_model_recovers_an_ar1_and_the_ar2_autocorrelation():
    rng = np.random.default_rng(3)
    e = rng.standard_normal(20000)
    x = np.empty_like(e)
    x[0] = e[0]
    for i in range(1, e.size):
        x[i] = 0.7 * x[i - 1] + e[i]
    ar = diagnostics.ar_model(x, [slice(0, 10000), slice(10000, 20000)])
    assert ar["order"] >= 1 and ar["phi"][0] == pytest.approx(0.7, abs=0.03)
    assert ar["rho1"] == pytest.approx(0.7, abs=0.03)
    assert ar["sigma2"] == pytest.approx(1.0, rel=0.05)
    # AR(2): rho1 = phi1/(1 - phi2), rho2 = phi1 rho1 + phi2 (Box & Jenkins)
    p1, p2 = 1.6, -0.8
    rho = diagnostics.ar_autocorr([p1, p2], 5)
    assert rho[1] == pytest.approx(p1 / (1 - p2), rel=1e-12)
    assert rho[2] == pytest.approx(p1 * rho[1] + p2, rel=1e-12)
    assert rho[5] == pytest.approx(p1 * rho[4] + p2 * rho[3], rel=1e-12)
    # white residuals: the sandwich is the scaled covariance s (J^T J)^-1
    J = rng.standard_normal((50, 3))
    cov, white = diagnostics.sandwich(J, None, np.ones(1), 2.5)
    np.testing.assert_allclose(cov, 2.5 * np.linalg.inv(J.T @ J), rtol=1e-10)


def test_ringing_inflates_the_covariance_and_lowers_n_eff():
    an_w, truth = recovery.synthetic_analysis("standard-solid", "white", 4)
    an_r, _ = recovery.synthetic_analysis("standard-solid", "ringing", 4)
    rw = idf.fit("standard-solid", an_w)
    rr = idf.fit("standard-solid", an_r)
    dw, dr = rw.diagnostics, rr.diagnostics
    assert abs(dw["rho1"]) < 0.4 and dw["n_eff"] > 0.7 * rw.ndata
    assert dr["rho1"] > 0.5 and dr["n_eff"] < 0.6 * rr.ndata
    assert 1.7 < dr["durbin_watson"] + 2 * dr["rho1"] < 2.3     # DW ~ 2 (1 - rho1)
    assert rr.redchi > 5                                       # ringing is not in the weights
    # the covariance intervals are wider than the naive ones (t * stderr)
    lo, hi = rr.intervals["k0"]
    naive = 2 * 1.96 * rr.stderr["k0"]
    assert (hi - lo) > 1.3 * naive
    assert all(x >= 1.0 for x in dr["inflation"]) and max(dr["inflation"]) > 1.5
    d = rr.to_dict()
    assert set(d["intervals"]) == set(rr.varied)
    assert d["interval_method"].startswith("covariance") and d["level"] == 0.95
    assert d["diagnostics"]["n_eff"] == pytest.approx(dr["n_eff"])


# ---------------------------------------------------------------------------
# model selection
# ---------------------------------------------------------------------------
def test_select_picks_the_standard_solid_and_ranks_with_weights():
    an, truth = recovery.synthetic_analysis("standard-solid", "white", 7)
    sel = idf.select(an, LINEAR)
    d = sel.to_dict()
    assert [r["model"] for r in d["ranking"]][0] in ("standard-solid",)
    assert sel.best == "standard-solid"
    aicc = [r["aicc"] for r in d["ranking"]]
    assert aicc == sorted(aicc)
    assert sum(r["weight"] for r in d["ranking"]) == pytest.approx(1.0)
    for r in d["ranking"]:
        assert {"model", "params", "aicc", "bic", "redchi", "weight"} <= set(r)
    kv = next(r for r in d["ranking"] if r["model"] == "kelvin-voigt")
    assert kv["delta"] > 10 and kv["weight"] < 1e-3     # a force step the data do not have
    assert "lowest AICc" in d["reason"] or "nested" in d["reason"]
    txt = str(sel)
    assert "| standard-solid |" in txt and "best: standard-solid" in txt
    # raw AICc (independent residuals) agrees with the lmfit definition
    f = sel.fits["standard-solid"]
    p, N = f.nvarys, f.ndata
    raw = N * math.log(f.chisqr / N) + 2 * p + 2 * p * (p + 1) / (N - p - 1)
    assert next(r for r in d["ranking"] if r["model"] == "standard-solid")["aicc_raw"] == \
        pytest.approx(raw)


def test_select_names_the_nested_maxwell_and_says_so():
    an = _trace(vi.Maxwell(3e6, 1500.0), 0.05, 2)
    sel = idf.select(an, ["maxwell", "standard-solid"])
    assert sel.best == "maxwell"
    assert "standard-solid contains maxwell" in sel.reason
    assert idf.contains("qlv", "maxwell") and not idf.contains("maxwell", "qlv")
    with pytest.raises(ValueError, match="criterion must be one of"):
        idf.select(an, LINEAR, criterion="dic")
    with pytest.raises(ValueError, match="unknown model family"):
        idf.select(an, ["spring"])


def test_seeded_slice_of_the_recovery_study_with_ringing():
    """Two replicates of benchmarks/study_identification.py (ringing + AR(1)
    noise): the true family is in the top 2 and its interval covers the truth."""
    for seed in (11, 12):
        out = recovery.replicate("standard-solid", "ringing", seed, models=LINEAR,
                                 methods=("covariance",))
        assert "standard-solid" in out["selection"]["ranking"][:2], out["selection"]
        assert out["redchi"] > 3 and out["n_eff"] < 0.8 * 36
        assert all(out["covered"]["covariance"].values()), out["intervals"]


def test_a_replicate_of_a_series_of_drops_is_one_joint_fit():
    """repeats=2: two traces of the same truth with their own noise (seeds (s, 0),
    (s, 1)), fitted jointly: one shift per trace, twice the data, the intervals
    cover; repeats below 1 is an error."""
    out = recovery.replicate("standard-solid", "white", 21, models=["maxwell", "standard-solid"],
                             methods=("covariance",), repeats=2)
    one = recovery.replicate("standard-solid", "white", 21, models=None,
                             methods=("covariance",))
    assert out["repeats"] == 2 and one["repeats"] == 1
    assert out["selection"]["best"] == "standard-solid"
    names = out["linear"]["names"]
    assert "shift[0]" in names and "shift[1]" in names and "shift[1]" not in one["linear"]["names"]
    assert out["linear"]["ndata"] > 1.8 * one["linear"]["ndata"]
    a, _ = recovery.synthetic_analysis("standard-solid", "white", [21, 0])
    b, _ = recovery.synthetic_analysis("standard-solid", "white", [21, 1])
    assert a.max_force != b.max_force
    assert all(out["covered"]["covariance"].values()), out["intervals"]
    with pytest.raises(ValueError, match="repeats must be a whole number >= 1, got 0"):
        recovery.replicate("standard-solid", "white", 21, models=None, repeats=0)


# ---------------------------------------------------------------------------
# intervals and flags
# ---------------------------------------------------------------------------
def test_profile_bootstrap_and_mcmc_cover_the_truth():
    an = _trace(vi.KelvinVoigt(2e6, 150.0), 0.05, 1, noise=1.0)
    r = idf.fit("kelvin-voigt", an, intervals="profile")
    assert r.interval_method.startswith("profile")
    cov = idf.fit("kelvin-voigt", an)
    for k, v in {"k": 2e6, "b": 150.0}.items():
        lo, hi = r.intervals[k]
        assert lo < v < hi
        c_lo, c_hi = cov.intervals[k]
        assert 0.6 < (hi - lo) / (c_hi - c_lo) < 1.6     # near-quadratic profile
    iv = r.conf_interval("bootstrap", 0.9, n_boot=20, seed=1)
    assert r.interval_method.startswith("sieve bootstrap (20 refits") and r.level == 0.9
    assert iv["k"][0] < 2e6 < iv["k"][1]
    pytest.importorskip("emcee")
    iv = r.conf_interval("mcmc", 0.95, steps=100, seed=2)
    assert r.interval_method.startswith("mcmc")
    assert iv["k"][0] < r.params["k"] < iv["k"][1]
    with pytest.raises(ValueError, match="level must be in"):
        r.conf_interval("profile", 1.5)
    with pytest.raises(ValueError, match="intervals must be one of"):
        idf.fit("kelvin-voigt", an, intervals="jackknife")


def test_bound_flags_with_the_transformed_scale_tolerance():
    an = _trace(vi.KelvinVoigt(2e6, 150.0), 0.05, 0)
    r = idf.fit("kelvin-voigt", an, bounds={"b": (10.0, 100.0)})
    assert any(f.startswith("at upper bound") for f in r.flags["b"])
    # interior, but 2 % from the upper bound on a log range of a factor 10.2:
    # within 2 % of the transformed range, so at the bound for reporting
    b = idf.fit("kelvin-voigt", an).params["b"]
    r2 = idf.fit("kelvin-voigt", an, bounds={"b": (b / 10, 1.02 * b)})
    assert r2.params["b"] == pytest.approx(b, rel=1e-3)
    assert any(f.startswith("at upper bound") for f in r2.flags["b"])
    assert "at upper bound" in r2.report()
    assert not r2.flags.get("k")


def test_hunt_crossley_k_and_n_give_the_force_scale_combination():
    an = _trace(nl.HuntCrossley(1e13, 0.8, 3.0), 0.05, 5)
    r = idf.fit("hunt-crossley", an)
    combo = next(c for c in r.combinations if {"K", "n"} <= set(c["params"]))
    xs = combo["bases"]["n"]                     # K x*^n is what the data fix
    assert 0.3 * an.max_displacement < xs < 3 * an.max_displacement
    # the combination is determined far better than K alone
    lo, hi = r.intervals["K"]
    assert combo["relative_error"] < 0.1 * (hi / lo - 1)
    assert "K" in combo["expression"] and "^n" in combo["expression"]


# ---------------------------------------------------------------------------
# repeats against heights
# ---------------------------------------------------------------------------
def test_linearity_separates_repeats_from_energy_dependence():
    kv = vi.KelvinVoigt(2e6, 150.0)
    hc = nl.HuntCrossley(1e13, 0.8, 3.0)
    heights = (0.025, 0.025, 0.1, 0.1)
    lin = [_trace(kv, h, 20 + i) for i, h in enumerate(heights)]
    lt = idf.linearity_test(lin, "kelvin-voigt")
    assert lt.groups == [0, 0, 1, 1] and lt.energy == "scatter"
    assert lt.verdict.startswith("consistent")
    stiff = [_trace(hc, h, 30 + i) for i, h in enumerate(heights)]
    lt2 = idf.linearity_test(stiff, "kelvin-voigt")
    assert lt2.verdict.startswith("rejected") and lt2.energy == "energy"
    assert "parameters change with impact energy" in lt2.verdict
    assert lt2.anova["k"]["p_value"] < 0.01 and lt2.to_dict()["energy"] == "energy"
    # repeats at one height of a stiffening layer: scatter only
    one = idf.linearity_test(stiff[:2], "kelvin-voigt")
    assert one.energy == "one height" and "no energy dependence can be tested" in one.verdict
    two = idf.linearity_test([stiff[0], stiff[2]], "kelvin-voigt")
    assert two.energy == "one per height" and "cannot tell: one trace per height" in two.verdict
    with pytest.raises(ValueError, match="groups must give one"):
        idf.linearity_test(lin, "kelvin-voigt", groups=[1, 2])


def test_select_passes_fixed_values_to_the_families_that_have_them():
    an = _trace(vi.Maxwell(3e6, 1500.0), 0.05, 3)
    sel = idf.select(an, ["maxwell", "standard-solid"], fixed={"rho": 0.5})
    assert not sel.failed
    assert sel.fits["standard-solid"].params["rho"] == 0.5
    assert "rho" not in sel.fits["standard-solid"].varied
    assert "rho" not in sel.fits["maxwell"].params


def test_a_parameter_the_data_do_not_fix_is_flagged_not_given_an_error():
    """A standard solid fitted to a Maxwell trace (rho = 0): rho is flagged not
    identifiable, its interval reaches towards the Maxwell limit over decades,
    while k0 and tau stay ordinary."""
    an = _trace(vi.Maxwell(3e6, 1500.0), 0.05, 3)
    r = idf.fit("standard-solid", an)
    fl = r.flags["rho"]
    assert any(f.startswith("not identifiable") for f in fl)
    lo, hi = r.intervals["rho"]
    assert lo < 0.01 and hi / lo > 30
    assert "k0" not in r.flags and "tau" not in r.flags
    assert r.intervals["k0"][0] < 3e6 < r.intervals["k0"][1]
    assert "not identifiable" in r.report()


def test_select_makes_the_requested_intervals_for_the_best_model_only():
    an = _trace(vi.Maxwell(3e6, 1500.0), 0.05, 2)
    sel = idf.select(an, ["kelvin-voigt", "maxwell"], intervals="profile", level=0.9)
    assert sel.best == "maxwell"
    assert sel.best_fit.interval_method.startswith("profile") and sel.best_fit.level == 0.9
    assert sel.fits["kelvin-voigt"].interval_method.startswith("covariance")


def test_select_with_and_without_gravity():
    an = _trace(vi.Maxwell(3e6, 1500.0), 0.1, 4)
    sel = idf.select(an, ["maxwell", "standard-solid"], g="both")
    names = {r["model"] for r in sel.ranking}
    assert names == {"maxwell", "standard-solid", "maxwell, g=0", "standard-solid, g=0"}
    g0 = sel.fits["maxwell, g=0"]
    assert all(d.g == 0.0 for d in g0._data) and sel.fits["maxwell"]._data[0].g == an.g
    # the traces have gravity: the fit without it is worse (same parameter count)
    assert g0.chisqr > sel.fits["maxwell"].chisqr
    assert idf.contains("standard-solid, g=0", "maxwell, g=0")
    assert not idf.contains("standard-solid", "maxwell, g=0")
    with pytest.raises(ValueError, match="g must be"):
        idf.select(an, ["maxwell"], g=-1.0)
    json.dumps(sel.to_dict(), default=float)


def test_select_on_two_heights_tests_linearity_of_the_best_linear_family():
    mx = vi.Maxwell(3e6, 1500.0)
    runs = [_trace(mx, 0.025, 5), _trace(mx, 0.1, 6)]
    sel = idf.select(runs, ["kelvin-voigt", "maxwell"])
    assert sel.best == "maxwell" and sel.linearity is not None
    assert sel.linearity.joint is sel.fits["maxwell"]          # the joint fit is reused
    assert sel.linearity.consistent and "linearity (maxwell): consistent" in sel.reason
    assert sel.to_dict()["linearity"]["energy"] == "one per height"
