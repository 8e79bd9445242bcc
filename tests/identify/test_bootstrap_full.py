"""The bootstrap whose samples are refitted by the whole fit (``refit="full"``).

With a fitted ringing the least squares have several minima along the ridge of
the model's onset against the ringing's first swing (identify.ringing); the fit
lands in one of them, and which one changes with the noise.  An interval built at
one minimum (covariance, profile, the bootstrap refitted from the best fit) does
not see that spread; refits by the whole fit (its starts, the ringing's grid and
restarts) do.  Coverage over many traces is the study's
(benchmarks/study_identification.py, docs/identification.md section 8).
"""

import numpy as np
import pytest

import viscoimpact as vi
from viscoimpact import _accel, identify
from viscoimpact.identify import recovery
from viscoimpact.identify.data import TraceData
from viscoimpact.identify.intervals import _baseline_innovations, _long_run
from viscoimpact.lab.synthesis import synthesize_trace


def _kv_trace(seed=3, noise=1.0):
    t, F = synthesize_trace(vi.KelvinVoigt(2e6, 150.0), 0.05, 1.0, g=0.0, pre=5e-4,
                            t_impact=5e-4, noise=noise, seed=seed)
    inside = (t > 4.6e-4) & (F > -10 * noise)
    last = np.nonzero(F > 5 * noise)[0][-1] + 4
    sel = inside & (np.arange(t.size) <= last)
    return TraceData(t[sel] - 5e-4, F[sel], 0.05, 1.0, 0.0, sigma=noise)


def test_full_refits_rerun_the_fit_on_every_sample():
    """Every sample goes through the whole fit (counted), its spread is of the
    covariance's size on a white-noise Kelvin-Voigt trace (one minimum), the
    intervals hold the truth and are never narrower than the covariance's."""
    d = _kv_trace()
    res = identify.fit("kelvin-voigt", d)
    cov = dict(res.intervals)
    calls = []
    whole = res._refit

    def counted(ds, timeout):
        calls.append(ds[0].force.copy())
        return whole(ds, timeout)
    res._refit = counted
    iv = res.conf_interval("bootstrap", n_boot=12, seed=1, refit="full")
    assert len(calls) == 12
    # each sample is new data: the fitted model plus simulated noise, not the trace
    assert not np.allclose(calls[0], d.force) and not np.allclose(calls[0], calls[1])
    assert res.diagnostics["bootstrap"] == {"refit": "full", "noise": "the residuals' AR model",
                                            "refits": 12}
    assert "each by the whole fit" in res.interval_method
    for k, v in {"k": 2e6, "b": 150.0}.items():
        assert iv[k][0] <= cov[k][0] and iv[k][1] >= cov[k][1]
        assert iv[k][0] < v < iv[k][1]
        sd = np.std(res._samples[:, res.varied.index(k)], ddof=1)
        i = res.varied.index(k)
        assert 0.3 < sd / np.sqrt(res._cov_eff[i, i]) < 3


def test_full_refits_keep_the_fit_s_parameter_space():
    """The refits have the fit's fixed values and bounds (not new defaults around
    each sample's guess)."""
    d = _kv_trace(seed=4)
    res = identify.fit("kelvin-voigt", d, fixed={"b": 150.0}, bounds={"k": (1e6, 4e6)})
    seen = []
    whole = res._refit

    def spy(ds, timeout):
        rb = whole(ds, timeout)
        seen.append((rb.params["b"], rb.bounds["k"], rb.varied))
        return rb
    res._refit = spy
    res.conf_interval("bootstrap", n_boot=10, seed=2, refit="full")
    assert len(seen) == 10
    for b, bk, varied in seen:
        assert b == 150.0 and bk == (1e6, 4e6) and "b" not in varied


def test_bad_refit_options_are_errors():
    d = _kv_trace()
    res = identify.fit("kelvin-voigt", d)
    with pytest.raises(ValueError, match=r"refit must be one of 'local', 'full', got 'all'"):
        res.conf_interval("bootstrap", n_boot=10, refit="all")
    res._refit = None       # a result no fit() made (e.g. fitted to the displacement)
    with pytest.raises(ValueError, match="refit='full' needs a result of identify.fit"):
        res.conf_interval("bootstrap", n_boot=10, refit="full")


def test_the_noise_before_the_impact_is_the_wider_one_under_a_ringing_fit():
    """On a trace of the study's ringing + AR(1) noise (lag-1 0.7) the residuals of a
    fit with ringing are near white; the noise before the impact keeps its AR(1):
    its long-run variance is the larger, and the full bootstrap draws from it."""
    an, _ = recovery.synthetic_analysis("kelvin-voigt", "ringing", 11,
                                        params={"k": 3e6, "b": 300.0})
    res = identify.fit("kelvin-voigt", an, ringing=True)
    phi_b, e_b = _baseline_innovations(res)
    assert 0.5 < phi_b[0] < 0.85
    from viscoimpact.identify.diagnostics import ar_model
    ar = ar_model(res.residual, res._segments)
    from scipy import signal
    e_r = np.concatenate([signal.lfilter(np.r_[1.0, -ar["phi"]], [1.0], res.residual[sg])
                          for sg in res._segments])
    assert _long_run(phi_b, e_b) > 1.5 * _long_run(ar["phi"], e_r)
    res.conf_interval("bootstrap", n_boot=10, seed=3, refit="full")
    assert res.diagnostics["bootstrap"]["noise"] == "the AR model of the noise before the impact"


@pytest.mark.skipif(not _accel.enabled(), reason="20 Hunt-Crossley fits with ringing: ~10 s "
                    "with numba, minutes on the numpy path; CI's numba pass runs it")
def test_the_full_bootstrap_sees_the_jumps_between_minima():
    """Hunt-Crossley with ringing, seed 6019 of the study: the fit's covariance
    interval of n misses the truth 3; refitted by the whole fit, the samples spread
    several times the covariance's standard error (the fit lands in other minima),
    that is flagged, and the interval holds the truth."""
    an, truth = recovery.synthetic_analysis("hunt-crossley", "ringing", 6019)
    res = identify.fit("hunt-crossley", an, ringing=True)
    lo, hi = res.intervals["n"]
    assert not lo < truth["n"] < hi
    # (with seed 0 no sample jumps, and the interval is the covariance's: 20 refits
    # are few for a spread made by rare jumps; the default is 200)
    iv = res.conf_interval("bootstrap", n_boot=20, seed=1, refit="full")
    assert iv["n"][0] < truth["n"] < iv["n"][1]
    assert iv["K"][0] < truth["K"] < iv["K"][1]
    assert any("several minima" in f for f in res.flags["n"])
