"""The covariance of a least-squares fit with correlated residuals, and the v0 term.

* **Exactly solvable.**  A linear model ``y = X beta + e`` with AR(1) noise
  (phi = 0.5, unit innovations) has the sampling covariance
  ``A X^T Sigma X A`` (``A = (X^T X)^-1``, ``Sigma_ij = phi^|i-j|/(1 - phi^2)``),
  computed here in closed form, not by the code under test.  Over seeded
  replicates the mean of :func:`diagnostics.hac` (Newey--West) and of the AR
  sandwich (:func:`diagnostics.residual_diagnostics`) must match it within a
  band, and their 95 % intervals must cover beta at the stated rate; the plain
  covariance ``s^2 A`` is a third of it (the factor ``(1 - phi)/(1 + phi)``)
  and covers ~74 %, so the test fails on it (checked in the test).
* **Through the fit.**  The same with the library's engine: the two-parameter
  pulse family of ``test_stderr_calibration.py`` fitted to AR(1) noise,
  ``conf_interval("covariance", estimator="hac"|"ar")`` against the closed
  form.
* **v0.**  The propagated variance of a fit with a stated ``v0_sd`` equals
  ``(du/dv0)^2 v0_sd^2`` with ``du/dv0`` from refits at ``v0 +- h`` (the
  derivative of the fitted parameters measured by refitting, not by the
  implicit-function formula under test).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy import stats
from scipy.linalg import toeplitz

from viscoimpact import identify as idf
from viscoimpact.identify import diagnostics, recovery
from viscoimpact.identify.data import TraceData

from test_stderr_calibration import (PULSE_TRUE, SIGMA, _basis, _pulse_data,  # noqa: E402
                                     _pulse_family)

PHI = 0.5


def _ar1(rng, n_rep, n, phi=PHI):
    e = np.empty((n_rep, n))
    e[:, 0] = rng.standard_normal(n_rep) / math.sqrt(1 - phi * phi)
    w = rng.standard_normal((n_rep, n))
    for i in range(1, n):
        e[:, i] = phi * e[:, i - 1] + w[:, i]
    return e


def _design(n):
    t = (np.arange(n) + 0.5) / n
    return np.column_stack(_basis(t * 1e-3))


def _true_cov(X, phi=PHI):
    A = np.linalg.inv(X.T @ X)
    S = toeplitz(phi ** np.arange(X.shape[0])) / (1 - phi * phi)
    return A @ X.T @ S @ X @ A


def test_hac_and_ar_sandwich_match_the_sampling_variance_of_ar1_noise():
    n, n_rep = 1000, 300
    rng = np.random.default_rng(20261217)
    X = _design(n)
    beta = np.array([1.0, 0.5])
    V = np.diag(_true_cov(X))
    A = np.linalg.inv(X.T @ X)
    E = _ar1(rng, n_rep, n)
    B = (X @ beta + E) @ X @ A
    v_hac, v_ar, v_plain = [], [], []
    cov_hac = cov_ar = cov_plain = np.zeros(2)
    for e, b in zip(E, B):
        r = X @ b - (X @ beta + e)
        C, info = diagnostics.hac(X, r)
        q = diagnostics.fixed_b_quantile(info["b"], 0.95, dof=n - 2)
        v_hac.append(np.diag(C))
        cov_hac = cov_hac + (np.abs(b - beta) <= q * np.sqrt(np.diag(C)))
        s2 = float(r @ r) / (n - 2)
        dg = diagnostics.residual_diagnostics(r, [slice(0, n)], 2, X, s2)
        v_ar.append(np.diag(dg["_cov_eff"]))
        qa = stats.t.ppf(0.975, dg["n_eff"] - 2)
        cov_ar = cov_ar + (np.abs(b - beta) <= qa * np.sqrt(np.diag(dg["_cov_eff"])))
        v_plain.append(s2 * np.diag(A))
        cov_plain = cov_plain + (np.abs(b - beta) <= 1.96 * np.sqrt(s2 * np.diag(A)))
    # the replicates themselves scatter as the closed form says (the set-up is right)
    assert np.all(np.abs(B.var(axis=0, ddof=1) / V - 1) < 0.2)
    ratio_hac = np.mean(v_hac, axis=0) / V
    ratio_ar = np.mean(v_ar, axis=0) / V
    ratio_plain = np.mean(v_plain, axis=0) / V
    # Newey-West is consistent but biased low at finite N (Bartlett truncation at
    # L ~ 15 and the residuals' loss of low frequencies): measured 0.87
    assert np.all((ratio_hac > 0.8) & (ratio_hac < 1.1)), ratio_hac
    assert np.all(np.abs(ratio_ar - 1) < 0.1), ratio_ar
    # the plain covariance: (1 - phi)/(1 + phi) = 1/3 of it
    assert np.all(ratio_plain < 0.45), ratio_plain
    # coverage of the 95 % intervals (binomial sd of a rate near 0.95 over 300: 1.3 %)
    assert np.all((cov_hac / n_rep > 0.90) & (cov_hac / n_rep < 0.985)), cov_hac / n_rep
    assert np.all((cov_ar / n_rep > 0.91) & (cov_ar / n_rep < 0.985)), cov_ar / n_rep
    assert np.all(cov_plain / n_rep < 0.82), cov_plain / n_rep


def test_hac_bandwidth_and_fixed_b_quantile():
    # white scores: Andrews' plug-in bandwidth is small; AR(1) scores with phi = 0.9: large
    rng = np.random.default_rng(3)
    n = 400
    X = np.ones((n, 1))
    _, w = diagnostics.hac(X, rng.standard_normal(n))
    _, c = diagnostics.hac(X, _ar1(rng, 1, n, 0.9)[0])
    assert w["bandwidth"] < 3 < 15 < c["bandwidth"] <= 0.5 * n
    assert c["b"] == pytest.approx(c["bandwidth"] / n)
    # Kiefer-Vogelsang: c(0) = 1.96, c(0.5) = 1.96 + 1.4847 + 0.104 - 0.06655
    assert diagnostics.fixed_b_quantile(0.0) == pytest.approx(1.959964, rel=1e-6)
    assert diagnostics.fixed_b_quantile(0.5) == pytest.approx(
        1.959964 * (1.96 + 1.4847 + 0.104 - 0.06655) / 1.96, rel=1e-6)
    # a given bandwidth is used (capped at half the segment)
    _, f = diagnostics.hac(X, rng.standard_normal(n), bandwidth=1e6)
    assert f["bandwidth"] == 0.5 * n
    # lags stay inside each segment: two independent halves give the sum of their parts
    r = rng.standard_normal(2 * n)
    J = np.ones((2 * n, 1))
    whole, _ = diagnostics.hac(J, r, [slice(0, n), slice(n, 2 * n)], bandwidth=5)
    a, _ = diagnostics.hac(J[:n], r[:n], bandwidth=5)
    b, _ = diagnostics.hac(J[n:], r[n:], bandwidth=5)
    # (J^T J)^-1 halves and the N/(N - p) factors differ: compare S = A^-1 C A^-1 / fac
    S = whole / (2 * n / (2 * n - 1)) * (2 * n) ** 2
    Sa = a / (n / (n - 1)) * n ** 2
    Sb = b / (n / (n - 1)) * n ** 2
    assert S[0, 0] == pytest.approx(Sa[0, 0] + Sb[0, 0], rel=1e-12)


def test_fit_covariance_estimators_with_ar1_noise():
    """The pulse family (linear in a, c) through the engine, 200 residuals of AR(1)
    noise of sd SIGMA/sqrt(1 - phi^2) weighted by SIGMA."""
    n, n_rep = 200, 120
    t = (np.arange(n) + 0.5) / n * 1e-3
    X = np.column_stack(_basis(t)) / SIGMA
    V = np.diag(_true_cov(X))
    rng = np.random.default_rng(11)
    E = _ar1(rng, n_rep, n) * SIGMA
    clean = np.column_stack(_basis(t)) @ [PULSE_TRUE["a"], PULSE_TRUE["c"]]
    fam = _pulse_family()
    sd = {"ar": [], "hac": [], "max": [], "plain": []}
    hits = {"ar": 0, "hac": 0, "max": 0}
    for e in E:
        r = idf.fit(fam, _pulse_data(clean + e, t), params=PULSE_TRUE, fit_shift=False)
        sd["plain"].append(r.stderr["a"])
        widths = {}
        for est in ("ar", "hac", "max"):
            iv = r.conf_interval("covariance", 0.95, estimator=est)
            widths[est] = iv["a"][1] - iv["a"][0]
            assert r.diagnostics["covariance_estimator"] == est
            assert ("HAC" in r.interval_method) == (est != "ar")
            k = r.varied.index("a")
            sd[est].append(math.sqrt(r._cov_eff[k, k]))
            hits[est] += iv["a"][0] <= PULSE_TRUE["a"] <= iv["a"][1]
        # "max": the wider of the two intervals (to rounding)
        assert widths["max"] == pytest.approx(max(widths["ar"], widths["hac"]), rel=1e-9)
    rms = {k: float(np.sqrt(np.mean(np.square(v)))) for k, v in sd.items()}
    true_sd = math.sqrt(V[0])
    assert 0.85 < rms["ar"] / true_sd < 1.15, rms
    assert 0.75 < rms["hac"] / true_sd < 1.1, rms
    assert rms["plain"] / true_sd < 0.65, rms
    assert hits["ar"] / n_rep > 0.88 and hits["hac"] / n_rep > 0.85, hits
    with pytest.raises(ValueError, match="estimator must be one of"):
        r.conf_interval("covariance", estimator="newey")


def test_v0_uncertainty_is_propagated_like_refits():
    an, truth = recovery.synthetic_analysis("standard-solid", "white", seed=5)
    d0 = TraceData.from_analysis(an)
    assert d0.v0_sd == 0.0
    base = idf.fit("standard-solid", d0)
    assert "v0_propagated" not in base.diagnostics
    sd = 0.01 * d0.v0
    res = idf.fit("standard-solid", dataclasses.replace(d0, v0_sd=sd))
    prop = res.diagnostics["v0_propagated"]
    assert prop["sd"] == {"trace 0": pytest.approx(sd)}
    assert "v0 uncertainty propagated" in res.interval_method
    # du/dv0 measured by refits at v0 +- h from the best fit (internal: ln k0, logit rho, ln tau)
    h = 2e-3 * d0.v0
    us = []
    for dv in (h, -h):
        r = idf.fit("standard-solid", dataclasses.replace(d0, v0=d0.v0 + dv),
                    params=base.model_params)
        us.append(np.array(r._u))
    grad = (us[0] - us[1]) / (2 * h)
    for k, name in enumerate(res.varied):
        if name.startswith("shift"):
            continue
        want = (grad[k] * sd) ** 2
        assert prop["variance"][name] == pytest.approx(want, rel=0.1), name
    # the intervals widen by exactly that variance
    k = res.varied.index("k0")
    assert res._cov_eff[k, k] == pytest.approx(base._cov_eff[k, k] + prop["variance"]["k0"],
                                               rel=1e-6)
    lo0, hi0 = base.intervals["k0"]
    lo, hi = res.intervals["k0"]
    # a 1 % v0 error dominates k0 (its noise error: ~0.6 %): the interval twice as wide
    assert math.log(hi / lo) > 1.5 * math.log(hi0 / lo0)


def test_ar_loglik_is_the_exact_gaussian_likelihood():
    rng = np.random.default_rng(8)
    r = _ar1(rng, 1, 120, 0.6)[0]
    m2ll, q = diagnostics.ar_loglik(r)
    ar = diagnostics.ar_model(r)
    assert q == ar["order"] >= 1
    R = toeplitz(diagnostics.ar_autocorr(ar["phi"], r.size - 1))
    s2 = float(r @ np.linalg.solve(R, r)) / r.size
    ll = stats.multivariate_normal(np.zeros(r.size), s2 * R).logpdf(r)
    # -2 ln L = m2ll + N + N ln(2 pi)
    assert -2 * ll == pytest.approx(m2ll + r.size * (1 + math.log(2 * math.pi)), rel=1e-9)
    # white residuals: lmfit's N ln(chi2 / N)
    w = rng.standard_normal(200)
    m2w, qw = diagnostics.ar_loglik(w)
    assert qw == 0 and m2w == pytest.approx(200 * math.log(float(w @ w) / 200), rel=1e-12)
    # two segments: the sum of their log-determinants, one variance
    m2s, _ = diagnostics.ar_loglik(np.r_[r, r], [slice(0, 120), slice(120, 240)])
    assert m2s == pytest.approx(2 * m2ll, rel=1e-9)
