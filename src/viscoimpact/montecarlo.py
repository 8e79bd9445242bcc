r"""Monte Carlo uncertainty propagation through :func:`viscoimpact.sweep`.

:func:`monte_carlo` draws the uncertain parameters from their distributions
(normal, lognormal, uniform, truncated, or the user's own samples), evaluates
every draw with :func:`viscoimpact.sweep` (so the chunking, the engines and the
bit-for-bit reproducibility are those of a sweep) and summarises each
characteristic quantity (mean, standard deviation, standard error, 95 %
interval of the mean, percentiles) in a :class:`MonteCarloResult`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ._display import Display
from ._validate import ParameterTypeError, as_count, as_param, is_quantity
from .impact import CHARACTERISTICS
from .sweep import SweepResult, sweep

__all__ = ["monte_carlo", "MonteCarloResult"]


#: two-sided 95 % quantile of the standard normal distribution
_Z95 = 1.959963984540054


def _describe(v, percentiles):
    """Statistics of the finite entries of ``v``."""
    v = np.asarray(v, dtype=float).reshape(-1)
    v = v[np.isfinite(v)]
    if v.size == 0:
        row = dict(mean=np.nan, std=np.nan, sem=np.nan, ci95_low=np.nan, ci95_high=np.nan,
                   n=0)
        row.update({f"p{q:g}": np.nan for q in percentiles})
        return row
    # in units of the largest value: sums of values near the double range
    # must not overflow
    top = float(np.max(np.abs(v)))
    top = top if top > 0 else 1.0
    u = v / top
    mean = float(u.mean()) * top
    std = (float(u.std(ddof=1)) if v.size > 1 else 0.0) * top
    sem = std / np.sqrt(v.size)
    with np.errstate(over="ignore"):
        row = dict(mean=mean, std=std, sem=sem, ci95_low=mean - _Z95 * sem,
                   ci95_high=mean + _Z95 * sem, n=int(v.size))
    for q, val in zip(percentiles, np.percentile(v, percentiles)):
        row[f"p{q:g}"] = float(val)
    return row


@dataclass(repr=False)
class MonteCarloResult(Display):
    """Monte Carlo propagation of input uncertainty to the characteristics.

    Attributes
    ----------
    samples : SweepResult
        The drawn inputs (``samples.inputs``) and every output per sample.
    n : int
        Number of samples.
    percentiles : tuple of float
        Percentiles reported by :meth:`summary`.
    """

    samples: SweepResult
    n: int
    percentiles: tuple[float, ...]

    def __getitem__(self, name: str) -> Any:
        """An output (``"max_force"``...) or a sampled input, per sample."""
        if name in self.samples.outputs:
            return self.samples.outputs[name]
        return self.samples.inputs[name]

    def summary(self, extra: Mapping[str, ArrayLike] | None = None) -> dict[str, dict[str, Any]]:
        r"""Statistics of every output over the samples.

        For each characteristic, over the samples where it is finite (a
        ``duration`` is ``inf`` without rebound; ``n`` says how many): the
        mean, the standard deviation ``std`` (``ddof=1``), the standard
        error of the mean ``sem = std/sqrt(n)``, the 95 % confidence interval
        of the mean ``ci95_low, ci95_high = mean -/+ 1.96 sem`` (normal
        approximation; its coverage is tested) and the percentiles of the
        distribution itself (``p2.5``, ``p50``, ``p97.5`` by default: the
        central 95 % interval of the output).  ``rebound`` gives the
        fraction of samples that rebound, with its standard error.

        ``extra``: optional dict ``name -> array`` of derived quantities per
        sample (e.g. a stress ``mc["max_force"] / area``), summarised alike.
        """
        out = {}
        for k in CHARACTERISTICS:
            out[k] = _describe(self.samples.outputs[k], self.percentiles)
        for k, v in (extra or {}).items():
            v = np.asarray(v, dtype=float)
            if v.shape != (self.n,):
                raise ValueError(f"extra quantity {k!r} must have shape ({self.n},), "
                                 f"got {v.shape}")
            out[k] = _describe(v, self.percentiles)
        reb = np.asarray(self.samples.outputs["rebound"], dtype=bool)
        p = float(reb.mean())
        out["rebound"] = dict(mean=p, sem=float(np.sqrt(p * (1 - p) / reb.size)), n=int(reb.size))
        return out

    def to_pandas(self, extra: Mapping[str, ArrayLike] | None = None) -> Any:
        """:meth:`summary` as a :class:`pandas.DataFrame`, one row per quantity."""
        import pandas as pd
        return pd.DataFrame(self.summary(extra)).T


def _dist_param(value, name, what, units=None, **kw):
    """A parameter of a named distribution (``what``) of ``name``: a finite real
    number, or a Quantity (converted to ``units``, the units of its first
    parameter, so that the draws carry them)."""
    label = f"{name} ({what})"
    if is_quantity(value):
        if units is None:
            units = value.units
        try:
            value = value.to(units).magnitude
        except Exception:
            raise ValueError(f"{label} must be a quantity in {units} (the units of the "
                             f"distribution's first parameter), got {value}") from None
    arr = as_param(value, label, **kw)
    if arr.ndim:
        raise ValueError(f"{label} must be a single number, got an array of shape {arr.shape}")
    # + 0.0: a sd of -0.0 passes ">= 0" but numpy's draws refuse it ("scale < 0",
    # naming no parameter; fuzz/fuzz_library.py seed 149)
    return float(arr) + 0.0, units


def _draw(dist, n, rng, name):
    """Draws of one parameter: ``(values, units)``, units None for plain SI."""
    if hasattr(dist, "rvs"):
        x = dist.rvs(size=n, random_state=rng)
        return as_param(x, name, positive=False).reshape(-1), None
    if isinstance(dist, tuple) and dist and isinstance(dist[0], str):
        kind, *args = dist
        if len(args) != 2:
            raise ValueError(f"distribution {dist!r} of {name!r} needs two parameters")
        if kind == "normal":
            mean, u = _dist_param(args[0], name, "normal mean", positive=False)
            sd, u = _dist_param(args[1], name, "normal sd", u, allow_zero=True)
            with np.errstate(over="ignore"):
                return rng.normal(mean, sd, n), u
        if kind == "uniform":
            lo, u = _dist_param(args[0], name, "uniform low", positive=False)
            hi, u = _dist_param(args[1], name, "uniform high", u, positive=False)
            if hi < lo:
                raise ValueError(f"{name} (uniform): high must be >= low, got low={lo!r}, "
                                 f"high={hi!r}")
            with np.errstate(over="ignore", invalid="ignore"):
                return rng.uniform(lo, hi, n), u
        if kind == "lognormal":
            # ("lognormal", median, sigma of log)
            med, u = _dist_param(args[0], name, "lognormal median")
            sig, _ = _dist_param(args[1], name, "lognormal sigma of log", "dimensionless",
                                 allow_zero=True)
            with np.errstate(over="ignore"):
                return med * np.exp(rng.normal(0.0, sig, n)), u
        raise ValueError(f"unknown distribution {kind!r} for {name!r}; use 'normal', "
                         "'uniform', 'lognormal' or a scipy.stats distribution")
    units = None
    if is_quantity(dist):
        units, dist = dist.units, dist.magnitude
    x = np.array(as_param(dist, name, positive=False), dtype=float)
    if x.ndim != 1:
        raise ValueError(f"user samples for {name!r} must be 1-D")
    return x, units


def _is_user_samples(dist):
    return not hasattr(dist, "rvs") and not (isinstance(dist, tuple) and dist
                                             and isinstance(dist[0], str))


def monte_carlo(model: type | Callable[..., Any], distributions: dict[str, Any],
                n: int = 10_000, *, fixed: dict[str, Any] | None = None,
                seed: int | np.random.Generator | None = None,
                percentiles: Sequence[float] = (2.5, 50.0, 97.5),
                truncate_positive: bool = True, **kwargs: Any) -> MonteCarloResult:
    r"""Propagate input uncertainty to every characteristic by Monte Carlo.

    Parameters
    ----------
    model : class or callable
        As in :func:`sweep`.
    distributions : dict
        For each uncertain parameter: a scipy.stats frozen distribution (any
        object with ``rvs(size, random_state)``), a tuple
        ``("normal", mean, sd)``, ``("uniform", low, high)``,
        ``("lognormal", median, sigma_log)``, or an array of user samples.
        The parameters are drawn independently, in the order given.
    n : int
        Number of samples (ignored for user sample arrays, which set it).
    fixed : dict
        Parameters held constant.
    seed : int or numpy.random.Generator
        The draws (and hence the results) are reproducible for a given seed.
    percentiles : sequence of float
        Percentiles of the outputs reported by ``summary()``.
    truncate_positive : bool
        Redraw non-positive draws of the distributions (physical parameters
        are positive; user samples are never changed); the fraction redrawn
        per parameter is in the result's ``samples.fixed['_redrawn']``.
    kwargs
        Passed to :func:`sweep` (``engine``, ``client``, ``chunk_size``, ...).
        Lazy dask outputs are computed.

    Returns
    -------
    MonteCarloResult
        ``summary()`` gives mean, std, standard error, a 95 % confidence
        interval of the mean and percentiles.
    """
    if not isinstance(distributions, dict) or not distributions:
        raise ParameterTypeError(f"distributions must be a non-empty dict parameter -> "
                                 f"distribution, got {distributions!r:.80}")
    n = as_count(n, "n")
    if not isinstance(truncate_positive, (bool, np.bool_)):
        raise ParameterTypeError(f"truncate_positive must be True or False, got "
                                 f"{truncate_positive!r:.80}")
    pct = as_param(percentiles, "percentiles", allow_zero=True, upper=100.0,
                   upper_inclusive=True)
    percentiles = tuple(float(q) for q in pct.reshape(-1))
    try:
        rng = np.random.default_rng(seed)
    except (TypeError, ValueError) as exc:
        raise ParameterTypeError(f"seed must be None, a non-negative integer or a "
                                 f"numpy.random.Generator, got {seed!r:.80} ({exc})") from None
    draws, redrawn = {}, {}
    for k, d in distributions.items():
        x, units = _draw(d, n, rng, k)
        if truncate_positive and not _is_user_samples(d):
            bad = ~(x > 0)
            redrawn[k] = float(bad.mean())
            tries = 0
            while bad.any():
                x[bad] = _draw(d, int(bad.sum()), rng, k)[0]
                bad = ~(x > 0)
                tries += 1
                if tries > 100:
                    raise ValueError(f"distribution of {k!r} gives almost no positive values")
        draws[k] = x if units is None else x * units
    lens = {np.size(v) for v in draws.values()}
    if len(lens) != 1:
        raise ValueError(f"sample arrays differ in length: { {k: np.size(v) for k, v in draws.items()} }")
    res = sweep(model, samples=draws, fixed=fixed, **kwargs)
    res.compute()
    res.fixed["_redrawn"] = redrawn
    return MonteCarloResult(res, lens.pop(), tuple(float(q) for q in percentiles))
