r"""Residual diagnostics of a fit and the covariance they imply.

Real drop-test residuals are dominated by sensor ringing: they are
correlated, and a covariance from :math:`(J^TJ)^{-1}` (even scaled by the
reduced :math:`\chi^2`, as lmfit's ``scale_covar``) is then over-confident.
This module measures the correlation and corrects for it:

* :func:`ar_model` fits an autoregressive model AR(q) to the residuals of
  each contiguous segment (one per trace) by Yule--Walker on the pooled
  autocovariances, the order :math:`q \le 4` chosen by BIC (an AR(2) follows
  a damped oscillation, i.e. ringing; the sieve bootstrap of
  :mod:`~viscoimpact.identify.intervals` uses the same model);
* :func:`sandwich` is the covariance of the least-squares estimate under that
  noise model, :math:`A J^T\Sigma J A` with :math:`A = (J^TJ)^{-1}` and
  :math:`\Sigma` the AR autocovariance (Toeplitz in each segment, scaled so
  that :math:`\Sigma_{ii} = \chi^2/\nu`): with white residuals it is lmfit's
  scaled covariance;
* :func:`residual_diagnostics` collects the lag-1 autocorrelation, the
  Durbin--Watson statistic, the AR model, the variance inflation of each
  parameter (sandwich over scaled covariance) and the **effective number of
  residuals** :math:`N_\mathrm{eff} = N/\bar I` (:math:`\bar I` the geometric
  mean inflation, at most :math:`N`): the number of independent residuals that
  would carry the same information about the parameters;
* :func:`hac` is the heteroscedasticity-and-autocorrelation-consistent
  (Newey--West) sandwich :math:`A\hat S A` from the *empirical* products of the
  scores :math:`v_t = J_t r_t` within each segment, Bartlett weights and
  Andrews' (1991) AR(1) plug-in bandwidth, with the fixed-b critical values of
  Kiefer & Vogelsang (2005) (:func:`fixed_b_quantile`): it needs no model of the
  noise, so it follows a ringing that decays over the contact (not stationary,
  which the AR model assumes).  A few lines of numpy: statsmodels'
  ``cov_hac`` computes the same :math:`\hat S` but not the fixed-b quantiles,
  the per-trace segments or the bandwidth rule on a sandwich of a non-linear
  fit's Jacobian, and would be a new dependency.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import solve_toeplitz

__all__ = ["ar_model", "ar_loglik", "ar_criteria", "sandwich", "hac", "fixed_b_quantile",
           "residual_diagnostics"]

#: Largest AR order tried.
MAX_AR_ORDER = 4


def _segments(n, segments):
    if not segments:
        return [slice(0, n)]
    return [s for s in segments if s.stop - s.start > 0]


def _autocov(r, segments, nlags):
    """Pooled biased autocovariances gamma_0..gamma_nlags (positive definite)."""
    num = np.zeros(nlags + 1)
    n_tot = 0
    for s in segments:
        x = r[s]
        n_tot += x.size
        for k in range(min(nlags, x.size - 1) + 1):
            num[k] += float(np.dot(x[:x.size - k], x[k:]))
    return num / max(n_tot, 1)


def ar_model(r, segments=None, max_order=MAX_AR_ORDER):
    r"""Autoregressive model of residuals: Yule--Walker on the pooled
    autocovariances of the segments, order by BIC.

    Parameters
    ----------
    r : array_like
        Residuals (weighted).
    segments : list of slice, optional
        Contiguous parts (one per trace); default the whole vector.
    max_order : int, optional
        Largest order tried (default 4).

    Returns
    -------
    dict
        ``phi`` (coefficients, :math:`r_t = \sum_i \phi_i r_{t-i} + e_t`),
        ``sigma2`` (innovation variance), ``gamma0`` (variance), ``order``,
        ``rho1`` (lag-1 autocorrelation).
    """
    r = np.asarray(r, float)
    segs = _segments(r.size, segments)
    shortest = min(s.stop - s.start for s in segs)
    q_max = int(max(0, min(max_order, shortest // 4)))
    g = _autocov(r, segs, max(q_max, 1))
    n = sum(s.stop - s.start for s in segs)
    if not g[0] > 0:
        return {"phi": np.zeros(0), "sigma2": 0.0, "gamma0": 0.0, "order": 0, "rho1": 0.0}
    best = (n * math.log(g[0]), np.zeros(0), g[0])
    for q in range(1, q_max + 1):
        try:
            phi = solve_toeplitz(g[:q], g[1:q + 1])
        except np.linalg.LinAlgError:
            break
        s2 = float(g[0] - np.dot(phi, g[1:q + 1]))
        if not s2 > 0:
            break
        # stationarity: all roots of 1 - sum phi z^i outside the unit circle
        if np.any(np.abs(np.roots(np.r_[-phi[::-1], 1.0])) <= 1.0 + 1e-9):
            break
        aic = n * math.log(s2) + q * math.log(n)          # BIC: no spurious orders
        if aic < best[0]:
            best = (aic, phi, s2)
    return {"phi": best[1], "sigma2": float(best[2]), "gamma0": float(g[0]),
            "order": int(best[1].size), "rho1": float(g[1] / g[0])}


def ar_autocorr(phi, nlags, gamma_head=None):
    """Autocorrelations 0..nlags of the AR(q) model ``phi`` (the Yule--Walker
    recursion from the first q + 1 values)."""
    q = len(phi)
    rho = np.zeros(nlags + 1)
    rho[0] = 1.0
    if q == 0:
        return rho
    # the first q autocorrelations solve the Yule-Walker equations
    A = np.zeros((q, q))
    b = np.zeros(q)
    for k in range(1, q + 1):          # rho_k = sum_i phi_i rho_|k-i|
        b[k - 1] = phi[k - 1]          # the i = k term has rho_0 = 1
        for i in range(1, q + 1):
            j = abs(k - i)
            if j == 0:
                continue
            A[k - 1, j - 1] -= phi[i - 1]
        A[k - 1, k - 1] += 1.0
    head = np.linalg.solve(A, b)
    m = min(q, nlags)
    rho[1:m + 1] = head[:m]
    for k in range(q + 1, nlags + 1):
        rho[k] = float(np.dot(phi, rho[k - q:k][::-1]))
    return rho


def sandwich(J, segments, rho, scale):
    r""":math:`A J^T\Sigma J A` with :math:`\Sigma_{ij} = s\,\rho_{|i-j|}` inside
    each segment (0 across segments).

    Parameters
    ----------
    J : ndarray (N, p)
        Jacobian of the weighted residuals.
    segments : list of slice
    rho : ndarray
        Autocorrelations at lags 0, 1, ... (``rho[0] = 1``); lags beyond its
        length are 0.
    scale : float
        Residual variance :math:`s` (the reduced chi-square, or 1).

    Returns
    -------
    cov, cov_white : ndarray (p, p)
        The sandwich and the white-noise covariance :math:`s A`.
    """
    J = np.asarray(J, float)
    A = np.linalg.pinv(J.T @ J, rcond=1e-15)
    segs = _segments(J.shape[0], segments)
    M = J.T @ J
    for k in range(1, len(rho)):
        if rho[k] == 0.0:
            continue
        Mk = np.zeros_like(M)
        for s in segs:
            Js = J[s]
            if Js.shape[0] > k:
                Mk += Js[:-k].T @ Js[k:]
        M = M + rho[k] * (Mk + Mk.T)
    return scale * (A @ M @ A), scale * A


def _n_lags(phi, n_max):
    """Lags until the AR autocorrelation has decayed below 1e-4."""
    if len(phi) == 0:
        return 0
    roots = np.roots(np.r_[-np.asarray(phi)[::-1], 1.0])
    r_min = float(np.min(np.abs(roots)))          # > 1: decay factor 1/r_min per lag
    lags = int(math.ceil(math.log(1e4) / math.log(r_min))) if r_min > 1 + 1e-12 else n_max
    return int(min(max(lags, len(phi)), n_max))


def residual_diagnostics(r, segments, nvarys, J=None, scale=None):
    r"""Diagnostics of weighted residuals and (with ``J``) the variance
    inflation of the parameters from their correlation.

    Parameters
    ----------
    r : array_like
        Weighted residuals at the solution.
    segments : list of slice or None
        Contiguous segments (one per trace); ``None`` for data that are not a
        time series (summary tables): independent residuals are assumed.
    nvarys : int
        Number of varied parameters.
    J : ndarray, optional
        Jacobian of ``r`` (internal coordinates).
    scale : float, optional
        Residual variance for the sandwich (default :math:`\chi^2/\nu`).

    Returns
    -------
    dict
        ``rho1``, ``durbin_watson``, ``ar_order``, ``ar_coef``,
        ``sigma_innov`` (innovation sd, weighted units), ``n_eff``,
        ``n_eff_ar1`` (:math:`N(1-\rho_1)/(1+\rho_1)`), and with ``J`` also
        ``inflation`` (one per varied parameter) and the private
        ``_cov_eff`` / ``_cov_white`` (internal coordinates).
    """
    r = np.asarray(r, float)
    N = r.size
    out = {"rho1": math.nan, "durbin_watson": math.nan, "ar_order": 0, "ar_coef": [],
           "sigma_innov": math.nan, "n_eff": float(N), "n_eff_ar1": float(N)}
    chisqr = float(np.dot(r, r))
    nfree = N - nvarys
    s = (chisqr / nfree if nfree > 0 else math.nan) if scale is None else float(scale)
    if segments is not None and N > 3 and chisqr > 0:
        segs = _segments(N, segments)
        ar = ar_model(r, segs)
        d2 = sum(float(np.sum(np.diff(r[sg]) ** 2)) for sg in segs)
        rho1 = ar["rho1"]
        out.update(rho1=rho1, durbin_watson=d2 / chisqr, ar_order=ar["order"],
                   ar_coef=[float(x) for x in ar["phi"]],
                   sigma_innov=math.sqrt(max(ar["sigma2"], 0.0)),
                   n_eff_ar1=float(N * min(1.0, (1 - rho1) / (1 + rho1))) if rho1 > -1
                   else float(N))
        longest = max(s_.stop - s_.start for s_ in segs)
        rho = ar_autocorr(ar["phi"], _n_lags(ar["phi"], longest))
    else:
        segs, rho = None, np.ones(1)
    if J is not None and J.size and math.isfinite(s):
        cov, white = sandwich(J, segs, rho, s)
        d_w, d_c = np.diag(white), np.diag(cov)
        with np.errstate(divide="ignore", invalid="ignore"):
            infl = np.where(d_w > 0, d_c / d_w, 1.0)
        infl = np.where(np.isfinite(infl) & (infl > 0), infl, 1.0)
        out["inflation"] = [float(x) for x in infl]
        gm = float(np.exp(np.mean(np.log(infl)))) if infl.size else 1.0
        out["n_eff"] = float(min(N, N / gm)) if gm > 0 else float(N)
        out["_cov_eff"], out["_cov_white"] = cov, white
    return out


def _andrews_bandwidth(V, segs):
    r"""Andrews' (1991) AR(1) plug-in bandwidth of the Bartlett kernel,
    :math:`L = 1.1447\,(\hat\alpha(1)\,N)^{1/3}` with
    :math:`\hat\alpha(1) = \sum_a 4\rho_a^2\sigma_a^4/((1-\rho_a)^6(1+\rho_a)^2)
    / \sum_a \sigma_a^4/(1-\rho_a)^4` over the score components :math:`a`
    (AR(1) coefficients :math:`\rho_a` pooled over the segments, capped at 0.97)."""
    num = den = 0.0
    for a in range(V.shape[1]):
        x0 = np.concatenate([V[s][:-1, a] for s in segs])
        x1 = np.concatenate([V[s][1:, a] for s in segs])
        d = float(np.dot(x0, x0))
        if not d > 0:
            continue
        rho = float(np.clip(np.dot(x0, x1) / d, -0.97, 0.97))
        s2 = float(np.mean((x1 - rho * x0) ** 2))
        num += 4 * rho * rho * s2 * s2 / ((1 - rho) ** 6 * (1 + rho) ** 2)
        den += s2 * s2 / (1 - rho) ** 4
    n = min(s.stop - s.start for s in segs)
    alpha = num / den if den > 0 else 0.0
    return float(1.1447 * (alpha * n) ** (1.0 / 3.0))


def hac(J, r, segments=None, bandwidth=None):
    r"""Newey--West (HAC) sandwich covariance of a least-squares estimate.

    :math:`C = A\hat S A\,N/(N-p)` with :math:`A = (J^TJ)^{-1}` and
    :math:`\hat S = \sum_{\mathrm{seg}}\sum_{|k|\le L} (1 - |k|/(L+1))
    \sum_t v_t v_{t+k}^T`, :math:`v_t = J_t^T r_t` (the scores), lags taken
    inside each segment only (one per trace).

    Parameters
    ----------
    J : ndarray (N, p)
        Jacobian of the weighted residuals at the solution.
    r : ndarray (N,)
        Weighted residuals at the solution.
    segments : list of slice, optional
        Contiguous parts (default: the whole vector).
    bandwidth : float, optional
        Truncation lag :math:`L` [samples]; default Andrews' AR(1) plug-in,
        at most half of the shortest segment.

    Returns
    -------
    cov : ndarray (p, p)
    info : dict
        ``bandwidth`` (:math:`L`), ``b`` (:math:`L/n`, :math:`n` the shortest
        segment: the fixed-b ratio of :func:`fixed_b_quantile`).
    """
    J = np.asarray(J, float)
    r = np.asarray(r, float)
    N, p = J.shape
    segs = _segments(N, segments)
    V = J * r[:, None]
    n = min(s.stop - s.start for s in segs)
    L = _andrews_bandwidth(V, segs) if bandwidth is None else float(bandwidth)
    L = float(min(max(L, 0.0), 0.5 * n))
    S = V.T @ V
    for k in range(1, int(math.floor(L)) + 1):
        w = 1.0 - k / (L + 1.0)
        G = np.zeros((p, p))
        for s in segs:
            Vs = V[s]
            if Vs.shape[0] > k:
                G += Vs[:-k].T @ Vs[k:]
        S += w * (G + G.T)
    A = np.linalg.pinv(J.T @ J, rcond=1e-15)
    fac = N / (N - p) if N > p else math.inf
    return fac * (A @ S @ A), {"bandwidth": L, "b": L / n if n else 0.0}


def fixed_b_quantile(b, level=0.95, dof=None):
    r"""Critical value of a HAC t-ratio (Bartlett kernel) with bandwidth ratio
    :math:`b = L/n` (Kiefer & Vogelsang 2005):
    :math:`c_{0.975}(b) = 1.96 + 2.9694 b + 0.4160 b^2 - 0.5324 b^3` (two-sided
    95 %); other levels scale the normal (or, with ``dof``, Student t) quantile
    by :math:`c_{0.975}(b)/1.96`, an approximation.

    Parameters
    ----------
    b : float
        Bandwidth over sample size, in [0, 1].
    level : float, optional
        Two-sided level in (0, 1).
    dof : float, optional
        Degrees of freedom of the base t quantile (default: normal).
    """
    from scipy import stats
    b = float(min(max(b, 0.0), 1.0))
    ratio = (1.96 + 2.9694 * b + 0.4160 * b * b - 0.5324 * b ** 3) / 1.96
    base = (stats.norm.ppf(0.5 + 0.5 * level) if dof is None
            else stats.t.ppf(0.5 + 0.5 * level, max(dof, 1.0)))
    return float(base * ratio)


def ar_loglik(r, segments=None, max_order=MAX_AR_ORDER):
    r"""Exact Gaussian log-likelihood of residuals under their AR model
    (:func:`ar_model`, Yule--Walker, order by BIC), the variance at its maximum.

    :math:`-2\ln L = N\ln\hat\sigma^2 + \sum_{\mathrm{seg}}\ln|R_\mathrm{seg}| + N`
    with :math:`R` the AR autocorrelation (Toeplitz per segment) and
    :math:`\hat\sigma^2 = \sum r^T R^{-1} r / N` -- without the constant
    :math:`N\ln 2\pi`, so that with white residuals it is lmfit's
    :math:`N\ln(\chi^2/N)` (+ N).

    Parameters
    ----------
    r : array_like
        Weighted residuals.
    segments : list of slice, optional
    max_order : int, optional

    Returns
    -------
    m2ll : float
        :math:`-2\ln L - N` (the term that replaces :math:`N\ln(\chi^2/N)`).
    order : int
        The AR order (parameters the noise model adds to the criterion).
    """
    from scipy.linalg import cho_factor, cho_solve, toeplitz
    r = np.asarray(r, float)
    segs = _segments(r.size, segments)
    ar = ar_model(r, segs, max_order)
    phi = ar["phi"]
    quad = logdet = 0.0
    for s in segs:
        x = r[s]
        if phi.size == 0:
            quad += float(np.dot(x, x))
            continue
        R = toeplitz(ar_autocorr(phi, x.size - 1))
        c = cho_factor(R, lower=True)
        quad += float(np.dot(x, cho_solve(c, x)))
        logdet += 2.0 * float(np.sum(np.log(np.diag(c[0]))))
    N = r.size
    return float(N * math.log(max(quad, 1e-300) / N) + logdet), int(phi.size)


def ar_criteria(res):
    """``aicc_ar``, ``bic_ar`` of a fit: the criteria of the exact Gaussian
    likelihood of its residuals under their own AR(q) model (k = p + q
    parameters), and ``ar_order`` q."""
    N = res.ndata
    if res._segments is None or N < 4:
        return {"aicc_ar": res.aicc, "bic_ar": res.bic, "ar_order": 0}
    m2ll, q = ar_loglik(res.residual, res._segments)
    k = res.nvarys + q
    aicc = m2ll + 2 * k + (2.0 * k * (k + 1) / (N - k - 1) if N > k + 1 else math.inf)
    return {"aicc_ar": float(aicc), "bic_ar": float(m2ll + k * math.log(N)), "ar_order": q}
