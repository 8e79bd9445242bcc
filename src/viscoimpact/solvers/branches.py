"""Branches of a Prony series that the exact solution treats specially.

:func:`merge_branches` merges equal and nearly equal relaxation times (their
repeated roots), and :func:`needs_numpy` tells which cases the compiled
kernels do not solve (those, and fast branches whose force the kernels' m(g -
x'') loses).  Split out of :mod:`viscoimpact.solvers.linear`, which
re-exports them.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["merge_branches", "needs_numpy", "fast_relaxation"]


#: branches whose relaxation rates differ by at most this relative gap are
#: chained into one cluster
_CLUSTER_GAP = 0.05
#: largest relative change of the relaxation stiffness that a merge may make
_MERGE_TOL = 1e-11
#: branches stiffer than this fraction of k0 only are kept (below: round-off)
_NEGLIGIBLE = 1e-16


def _gauss_bound(s, q):
    r"""Bound of :math:`|k(t) - k_q(t)|/K` for the ``q``-node Gauss rule of a
    cluster of rates of relative spread ``s``: the quadrature error of
    :math:`e^{-\lambda t}`, whose :math:`2q`-th derivative in :math:`\lambda`
    is :math:`t^{2q}e^{-\lambda t}`, maximised over :math:`t`."""
    n = 2 * q
    return s ** n * (n / np.e) ** n / math.factorial(n)


def _gauss_nodes(lam, w, q):
    """``q``-node Gauss rule of the discrete measure ``sum w_i delta(lam_i)``
    (Stieltjes recurrence in the scaled variable u in [0, 1], Golub-Welsch):
    returns (rates, weights)."""
    lo, span = lam[0], lam[-1] - lam[0]
    u = (lam - lo) / span
    a, bb = np.zeros(q), np.zeros(q)
    p_prev, p = np.zeros_like(u), np.ones_like(u)
    norm_prev = 1.0
    for j in range(q):
        norm = np.sum(w * p * p)
        a[j] = np.sum(w * u * p * p) / norm
        bb[j] = norm / norm_prev if j else 0.0
        p_prev, p = p, (u - a[j]) * p - bb[j] * p_prev
        norm_prev = norm
    off = np.sqrt(bb[1:])
    nodes, vecs = np.linalg.eigh(np.diag(a) + np.diag(off, 1) + np.diag(off, -1))
    return lo + span * nodes, w.sum() * vecs[0] ** 2


def _merge_case(k, tau, k0=None):
    """The branches of one case with equal relaxation times summed (exact:
    their forces obey one equation) and every cluster of four or more nearly
    equal rates replaced by the Gauss rule with the fewest nodes whose bound
    (:func:`_gauss_bound`) is <= _MERGE_TOL; branches below round-off of the
    instantaneous stiffness ``k0`` dropped; ``None`` if nothing changes."""
    dropped = False
    if k0 is not None:
        keep = k > _NEGLIGIBLE * k0
        dropped = not keep.all()
        k, tau = k[keep], tau[keep]
    lam = 1.0 / tau
    ul, inv = np.unique(lam, return_inverse=True)
    uk = np.bincount(inv.reshape(-1), weights=k)
    changed = dropped or ul.size < lam.size
    out_l, out_k = [], []
    start = 0
    for j in range(1, ul.size + 1):
        if j < ul.size and ul[j] - ul[j - 1] <= _CLUSTER_GAP * ul[j]:
            continue
        cl, ck = ul[start:j], uk[start:j]
        if cl.size >= 4:
            s = (cl[-1] - cl[0]) / cl[0]
            q = next(q for q in range(1, cl.size + 1)
                     if q == cl.size or _gauss_bound(s, q) <= _MERGE_TOL)
            if q < cl.size:
                cl, ck = _gauss_nodes(cl, ck, q)
                changed = True
        out_l.extend(cl)
        out_k.extend(ck)
        start = j
    if not changed:
        return None
    return np.asarray(out_k, dtype=float), 1.0 / np.asarray(out_l, dtype=float)


def merge_branches(k, tau, kinf=None):
    """Merge equal and nearly equal relaxation times of ``N`` cases (k, tau
    of shape (N, n)).

    Equal times give a repeated root of the characteristic polynomial that
    cancels against the numerator, and a cluster of nearly equal ones roots
    whose residues are differences of huge numbers; both are removed here.
    With ``kinf``, branches whose stiffness is below round-off (1e-16) of the
    instantaneous stiffness are dropped (their roots, a relative 1e-22 from
    -1/tau_i, came out on the wrong side of zero: an overflowing exponential).
    Returns ``None`` when no case changes, otherwise a list of
    ``(idx, k', tau')`` covering every case, each group of one branch count.
    """
    N, n = k.shape
    k0 = None if kinf is None else kinf + k.sum(axis=1)
    tiny = np.zeros(N, dtype=bool) if k0 is None else (k <= _NEGLIGIBLE * k0[:, None]).any(axis=1)
    if n < 2 and not tiny.any():
        return None
    lam = np.sort(1.0 / tau, axis=1)
    d = np.diff(lam, axis=1)
    flag = (d == 0).any(axis=1) | tiny
    if n >= 4:
        near = d <= _CLUSTER_GAP * lam[:, 1:]
        flag |= (near[:, :-2] & near[:, 1:-1] & near[:, 2:]).any(axis=1)
    merged = {}
    for i in np.nonzero(flag)[0]:
        r = _merge_case(k[i], tau[i], None if k0 is None else k0[i])
        if r is not None:
            merged[int(i)] = r
    if not merged:
        return None
    out = []
    plain = np.setdiff1d(np.arange(N), np.fromiter(merged, dtype=np.intp))
    if plain.size:
        out.append((plain, k[plain], tau[plain]))
    by_n = {}
    for i, (kk, _) in merged.items():
        by_n.setdefault(kk.size, []).append(i)
    for ids in by_n.values():
        ids = np.asarray(ids, dtype=np.intp)
        out.append((ids, np.stack([merged[i][0] for i in ids]),
                    np.stack([merged[i][1] for i in ids])))
    return out


#: a relaxation rate more than this many times the slowest rate of the
#: contact (sqrt(k0/m), sqrt(kinf/m)): the numpy path (see fast_relaxation)
_FAST_RELAXATION = 1e6


def fast_relaxation(kinf, k, tau, m):
    """True if any of the flat cases (``kinf``, ``m`` (N,), ``k``, ``tau``
    (N, n)) has two or more branches and a relaxation rate 1/tau_i above
    ``_FAST_RELAXATION`` times sqrt(k0/m) or sqrt(kinf/m): the compiled
    kernels make the force as m(g - x''), which multiplies the round-off of
    the fast residues of x by the squared rate (rates 1e20 times the contact's
    gave max_force = 5e28 N for 1.27 N, and a duration of 1e-39 s with a
    restitution of -1); :meth:`LinearImpactSolution.force` is accurate there.
    One branch is exempt: its fast residue in x comes out 0 and the force
    lacks only its transient, below 1/_FAST_RELAXATION of its size."""
    if k.shape[1] < 2 or not k.size:
        return False
    with np.errstate(all="ignore"):
        k0 = kinf + k.sum(axis=1)
        slow = np.sqrt(np.where(kinf > 0, kinf, k0) / m)
        fast = np.max(1.0 / tau, axis=1)
        return bool(np.any(~(fast <= _FAST_RELAXATION * slow)))


def needs_numpy(kinf, k, tau, m):
    """True if the flat cases must be solved by the numpy path, not by the
    compiled kernels: relaxation times that :func:`merge_branches` changes,
    or :func:`fast_relaxation`."""
    return merge_branches(k, tau, kinf) is not None or fast_relaxation(kinf, k, tau, m)

