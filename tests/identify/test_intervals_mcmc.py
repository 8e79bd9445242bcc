"""MCMC intervals of a fit whose parameters are strongly correlated and one of them
unbounded on its internal scale (Hunt--Crossley: K and n correlated beyond 0.999, K
on (0, inf)): the walkers' start was NaN (-inf + 1e-9 * inf) and emcee refused the
ball of an ill-conditioned covariance ("Initial state has a large condition
number"); found through ``viscoimpact fit --interval mcmc``."""

import math

import numpy as np
import pytest

from viscoimpact import identify as idf
from viscoimpact.identify import recovery
from viscoimpact.lab.analysis import analyze_trace
from viscoimpact.lab.synthesis import synthesize_trace

pytest.importorskip("emcee")


def _hunt_crossley_fit(seed):
    """A Hunt--Crossley fit of a noisy synthetic drop (noise 0.5 % of the peak)."""
    mdl, _ = recovery.truth_model("hunt-crossley")
    t, F = synthesize_trace(mdl, 0.1, h0=0.05, rate=50e3, pre=1e-3, post=0.5e-3,
                            t_impact=1e-3 + 0.37 / 50e3)
    rng = np.random.default_rng(seed)
    an = analyze_trace(t, F + 5e-3 * F.max() * rng.standard_normal(t.size), "force", 0.1,
                       h0=0.05)
    return idf.fit("hunt-crossley", an)


def test_mcmc_of_correlated_unbounded_parameters_runs_and_covers_the_fit():
    r = _hunt_crossley_fit(0)
    assert not np.isfinite(r._eng.lb[0])              # K: (0, inf) -> internal (-inf, inf)
    assert any("correlation beyond 0.999" in f for f in r.flags["K"])
    iv = r.conf_interval("mcmc", 0.95, steps=40, burn=10, seed=1)
    assert r.interval_method.startswith("mcmc (emcee, 40 steps")
    for k in ("K", "c", "n"):
        lo, hi = iv[k]
        assert math.isfinite(lo) and math.isfinite(hi) and lo < hi, (k, iv[k])
    # the chain stays around the best fit of the damping (well identified)
    assert iv["c"][0] < r.params["c"] < iv["c"][1]
    assert iv["n"][0] < r.params["n"] < iv["n"][1]


def test_mcmc_out_of_time_prints_no_traceback(capfd):
    """The time budget ends the chain between steps: emcee printed the traceback of
    the stop raised inside the log-probability ("emcee: Exception while calling your
    likelihood function", 7 lines) before the command's one-line error (fuzz ``fit``
    entry: ``fit good.csv --interval mcmc --timeout 1``)."""
    r = _hunt_crossley_fit(1)
    capfd.readouterr()
    with pytest.raises(ValueError, match="the MCMC ran only"):
        r.conf_interval("mcmc", 0.95, steps=100000, burn=10, seed=1, timeout=1e-9)
    out, err = capfd.readouterr()
    assert "Traceback" not in err + out and "emcee" not in err + out, err
