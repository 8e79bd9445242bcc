"""Input validation at the library boundary.

Every public entry point converts its physical inputs with :func:`as_param`,
which raises a :class:`ValueError` naming the parameter, the offending value
and the allowed range.  No NaN or infinity is ever passed on silently.
"""

from __future__ import annotations

import numpy as np

__all__ = ["as_param"]


def _describe(bad):
    bad = np.asarray(bad)
    if bad.size == 1:
        return repr(float(bad.reshape(-1)[0]))
    return f"{float(bad.reshape(-1)[0])!r} (first of {bad.size} offending entries)"


def as_param(value, name, *, positive=True, allow_zero=False, upper=None,
             upper_inclusive=False, unit=""):
    """Convert ``value`` to a float array and check its range.

    Parameters
    ----------
    value : array_like
        The value given by the user.
    name : str
        Parameter name used in the error message.
    positive : bool
        Require ``value > 0`` (or ``>= 0`` with ``allow_zero``).
    allow_zero : bool
        Accept zero when ``positive`` is set.
    upper : float, optional
        Upper bound (exclusive unless ``upper_inclusive``).
    unit : str
        Unit shown in the message.

    Returns
    -------
    numpy.ndarray
        ``float64`` array (0-d for scalars).
    """
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number or array of real numbers, "
                         f"got {value!r}") from None
    unit_s = f" {unit}" if unit else ""
    if arr.size == 0:
        raise ValueError(f"{name} must not be empty")
    bad = ~np.isfinite(arr)
    if bad.any():
        raise ValueError(f"{name} must be finite, got {_describe(arr[bad])}")
    if positive:
        bad = arr < 0 if allow_zero else arr <= 0
        if bad.any():
            rng = ">= 0" if allow_zero else "> 0"
            raise ValueError(f"{name} must be {rng}{unit_s}, got {_describe(arr[bad])}")
    if upper is not None:
        bad = arr > upper if upper_inclusive else arr >= upper
        if bad.any():
            rng = f"<= {upper}" if upper_inclusive else f"< {upper}"
            raise ValueError(f"{name} must be {rng}{unit_s}, got {_describe(arr[bad])}")
    return arr


def check_relaxes(why, **arrays):
    """Raise ValueError unless the arrays (k0, kinf first, then any others
    that must broadcast with them) broadcast and kinf < k0 everywhere; ``why``
    is the parenthesised reason in the message."""
    names = list(arrays)
    try:
        k0b, kib, *_ = np.broadcast_arrays(*arrays.values())
    except ValueError:
        shapes = ", ".join(str(np.shape(a)) for a in arrays.values())
        which = " and ".join(names) if len(names) == 2 else ", ".join(names)
        raise ValueError(f"{which} do not broadcast: shapes {shapes}") from None
    bad = kib >= k0b
    if bad.any():
        raise ValueError(f"kinf must be < k0 ({why}), got kinf="
                         f"{float(kib[bad].reshape(-1)[0])!r} with k0="
                         f"{float(k0b[bad].reshape(-1)[0])!r}")
