#!/usr/bin/env python3
r"""Throughput, memory and engine agreement of ``vi.sweep``, side by side.

Run from the repository root::

    python3 benchmarks/bench_sweep.py            # benchmark of record (~10 min)
    python3 benchmarks/bench_sweep.py --quick    # smoke run, N / 10 (~2 min)
    python3 benchmarks/bench_sweep.py --json out.json

This is a script, not a test.  In ONE run it measures:

A. closed forms: a sweep of Kelvin--Voigt and of Maxwell over a grid of
   ``N = 10**7`` cases (``k`` x ``b``, log-spaced, under- and over-damped),
   against the *bare pass* ``np.exp(np.arctan(np.sqrt(a)))`` over a float64
   array ``a`` of the same ``N`` (the limit: three ufunc passes, what one line
   of user numpy costs; best of 3), run just before each measurement.  Rows:
   the library sweep; the same with one ``impact`` call per 2**14-case
   block (``sweep._BLOCK = 2**14``); ``vi.impact`` alone on the ``N`` flat cases
   (the closed form without the sweep); the sweep machinery alone (``impact``
   replaced by a stub returning constant outputs: building the parameters of
   every block, the model, storing seven outputs); and a PROTOTYPE compiled
   C kernel of the Kelvin--Voigt closed form (gcc + libmvec, built if a C
   compiler is found; a proposal for the core), alone and in the sweep.
B. the standard solid and a two-branch Prony series (exact solution + event
   search) over ``N = 10**6`` random cases, single process and, for the
   standard solid, a process pool of 2.
C. dask: a ``distributed.LocalCluster`` of 2 worker processes (1 thread
   each) against the single-process path on the same inputs: Kelvin--Voigt
   over ``10**7`` cases (gathered to the client, and reduced on the cluster
   without gathering) and the standard solid over ``2 10**5`` cases; every
   output compared to the last bit.
D. memory: one subprocess per ``N`` (``10**6`` and ``10**7``), peak RSS
   (``ru_maxrss``) and tracemalloc peak of a Kelvin--Voigt grid sweep with
   ``out=DIR`` files, of a dask reduction (lazy arrays, threaded scheduler)
   and, for contrast, of the in-memory sweep.

E. (issue 17) the sweep of Kelvin--Voigt and Maxwell against its kernel called
   directly over the same ``N = 2**22`` cases, per chunk size 2^12 ... 2^20 and
   the default (``--chunks-only``): the target is >= 0.8.
F. (issue 17) the closed-form kernels alone -- numpy blocks, the compiled
   loop of the accelerator, the C prototype -- against the bare pass over the
   same ``N`` (``--closed-only``).

The machine is assumed shared and loaded: every rate is given in wall time
and in CPU time of the process (``time.process_time``, what the process
itself spent, insensitive to waiting for a CPU), and every ratio is formed
from measurements taken back to back in the same round; the tables report
medians over ``--rounds`` rounds.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import gc
import json
import os
import platform
import resource
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

from _bench_common import git_commit

import viscoimpact as vi

# the module (the package's attribute ``sweep`` is the function)
sw = sys.modules["viscoimpact.sweep"]

CHAR = tuple(vi.CHARACTERISTICS)
M_KG, V0 = 0.1, 1.0


# ---------------------------------------------------------------------------
# PROTOTYPE (a proposal for the core, not library code)
# ---------------------------------------------------------------------------
class _ProtoResult:
    def __init__(self, out):
        self.__dict__.update(out)
        self.rebound = np.isfinite(out["duration"])


# A compiled prototype: the same Kelvin--Voigt formulas as one C loop that
# gcc vectorises with glibc's libmvec (atan2, exp, log, log1p in AVX-512);
# -ffast-math reorders operations, so results differ from the library by a
# few ulp (the largest relative difference is reported).  Built only if a C
# compiler is found; not library code.
C_SOURCE = r"""
#include <math.h>
#define BODY(UNDER_ONLY) \
    for (long i = s0; i < s1; i++) { \
        double skm = sqrt(k[i] * m[i]); \
        double w0 = skm / m[i]; \
        double eta = b[i] / (2.0 * skm); \
        double e2 = eta * eta; \
        double w = 1.0 - e2; \
        double s = sqrt(fabs(w)); \
        double A; \
        if (UNDER_ONLY) A = atan2(s, eta) / s; else { \
            double Au = atan2(s, eta) / s; \
            double Ao = 0.5 * (log1p(s / eta) + log(eta) + log(eta + s)) / s; \
            double z2 = w / e2, acc = 0.0; \
            for (int j = 10; j >= 0; j--) acc = 1.0 / (2 * j + 1) - z2 * acc; \
            A = fabs(w) < 1e-3 ? acc / eta : (w > 0 ? Au : Ao); } \
        double sp = sqrt(fmax(w, 0.0)); \
        double tMh = eta < 0.5 ? atan2(sp * (1.0 - 4.0 * e2), eta * (3.0 - 4.0 * e2)) / sp : 0.0; \
        double FMh = eta < 0.5 ? exp(-eta * tMh) : 2.0 * eta; \
        double x = exp(-eta * A); \
        tc[i] = 2.0 * A / w0; e[i] = x * x; xm[i] = v[i] / w0 * x; tm[i] = A / w0; \
        FM[i] = m[i] * v[i] * w0 * FMh; tM[i] = tMh / w0; }

void kv(long n, const double *restrict k, const double *restrict b, const double *restrict m,
        const double *restrict v, double *restrict tc, double *restrict e, double *restrict xm,
        double *restrict tm, double *restrict FM, double *restrict tM)
{
    for (long s0 = 0; s0 < n; s0 += 256) {   /* blocks without (near-)over-damped cases */
        long s1 = s0 + 256 < n ? s0 + 256 : n;   /* skip the artanh and series branches */
        double emax = 0.0;
#pragma omp simd reduction(max:emax)
        for (long i = s0; i < s1; i++) {
            double eta = b[i] / (2.0 * sqrt(k[i] * m[i])); emax = eta > emax ? eta : emax; }
        if (emax < 0.999) {
#pragma omp simd
            BODY(1)
        } else {
#pragma omp simd
            BODY(0)
        }
    }
}
"""
_CLIB = None


def c_prototype():
    """Compile the C prototype (once); None without a C compiler."""
    global _CLIB
    if _CLIB is not None:
        return _CLIB or None
    import ctypes
    cc = shutil.which("gcc") or shutil.which("cc")
    _CLIB = False
    if cc is None:
        return None
    d = tempfile.mkdtemp(prefix="bench_sweep_c_")
    src, lib = os.path.join(d, "kv.c"), os.path.join(d, "kv.so")
    with open(src, "w") as f:
        f.write(C_SOURCE)
    flags = ["-O3", "-march=native", "-ffast-math", "-fopenmp-simd", "-fPIC", "-shared"]
    r = subprocess.run([cc, *flags, src, "-o", lib, "-lmvec", "-lm"], capture_output=True)
    if r.returncode != 0:
        return None
    dll = ctypes.CDLL(lib)
    P = ctypes.POINTER(ctypes.c_double)
    dll.kv.argtypes = [ctypes.c_long] + [P] * 10
    dll.kv.restype = None

    def kernel(k, b, m, v0, out):
        arrs = [np.ascontiguousarray(np.broadcast_to(np.asarray(a, float), out["duration"].shape))
                for a in (k, b, m, v0)]
        dll.kv(arrs[0].size, *[a.ctypes.data_as(P) for a in arrs],
               *[out[n].ctypes.data_as(P) for n in CHAR])
        return out
    _CLIB = kernel
    return kernel


def c_impact(model, m, v0=None, *, h0=None, g=0.0, separation="force"):
    """``vi.impact`` with the compiled prototype for Kelvin--Voigt."""
    kernel = c_prototype()
    if (type(model) is not vi.KelvinVoigt or v0 is None or np.any(g)
            or separation != "force"):
        return vi.impact(model, m, v0, h0=h0, g=g, separation=separation)
    shape = np.broadcast_shapes(np.shape(model.k), np.shape(model.b), np.shape(m), np.shape(v0))
    N = int(np.prod(shape))
    flat = lambda a: np.broadcast_to(np.asarray(a, dtype=float), shape).reshape(-1)  # noqa: E731
    out = {n: np.empty(N) for n in CHAR}
    kernel(flat(model.k), flat(model.b), flat(m), flat(v0), out)
    return _ProtoResult({n: v.reshape(shape) for n, v in out.items()})


def c_into(dest, model, m, v0=None, *, h0=None, g=0.0, separation="force"):
    """``impact._impact_into`` (what the sweep calls per block) with the
    compiled prototype for Kelvin--Voigt, writing into the outputs."""
    kernel = c_prototype()
    if (type(model) is not vi.KelvinVoigt or v0 is None or np.any(g)
            or separation != "force"):
        return _REAL_INTO(dest, model, m, v0, h0=h0, g=g, separation=separation)
    shape = np.broadcast_shapes(np.shape(model.k), np.shape(model.b), np.shape(m), np.shape(v0))
    kernel(model.k, model.b, m, v0, dest)
    np.isfinite(dest["duration"], out=dest["rebound"])
    return shape


def stub_into(dest, model, m, v0=None, *, h0=None, g=0.0, separation="force"):
    """Nothing computed: what the sweep machinery alone costs (the parameters
    of a block, building the model; the outputs are written in place)."""
    return np.broadcast_shapes(np.shape(model.k), np.shape(model.b))


_REAL_INTO = sw._impact_into


class patched:
    """Context: ``vi.sweep`` with the prototype kernel (or a stub) and/or
    another block."""

    def __init__(self, block=None, impact=None):
        self.impact, self.block = impact, block

    def __enter__(self):
        self.saved = sw._impact_into, sw._BLOCK
        if self.impact is not None:
            sw._impact_into = self.impact
        if self.block is not None:
            sw._BLOCK = self.block

    def __exit__(self, *exc):
        sw._impact_into, sw._BLOCK = self.saved


# ---------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------
def timed(fn):
    gc.collect()
    w, c = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w, time.process_time() - c


def bare_pass(a, repeat=3):
    """Best of ``repeat`` bare passes (wall, CPU) [s]: the limit."""
    def run():
        np.exp(np.arctan(np.sqrt(a)))
    ts = [timed(run)[1:] for _ in range(repeat)]
    return min(t[0] for t in ts), min(t[1] for t in ts)


def kv_grid(N):
    """A grid of about N cases (k x b); over Kelvin--Voigt eta = 0.005..5,
    Maxwell zeta = 0.05..50 at m = 0.1 kg."""
    nk = int(round(np.sqrt(N * 1.6)))
    nb = N // nk
    return dict(k=np.geomspace(1e5, 1e7, nk), b=np.geomspace(10.0, 1e3, nb))


def identical(r1, r2):
    return all(np.array_equal(np.asarray(r1[k]), np.asarray(r2[k]), equal_nan=True)
               and np.asarray(r1[k]).dtype == np.asarray(r2[k]).dtype for k in sw.OUTPUTS)


def med(xs):
    return float(np.median(xs))


def fmt_rate(x):
    return f"{x / 1e6:.2f} M/s" if x >= 1e6 else f"{x / 1e3:.1f} k/s"


def two_branch(p):
    return vi.Prony(p["kinf"], [p["k1"], p["k2"]], [p["tau1"], p["tau2"]])


def env_info():
    import dask
    import distributed
    import scipy
    commit = git_commit()
    return dict(date=_dt.datetime.now().isoformat(timespec="seconds"),
                command=" ".join([os.path.basename(sys.executable)] + sys.argv),
                python=platform.python_version(), numpy=np.__version__,
                scipy=scipy.__version__, dask=dask.__version__,
                distributed=distributed.__version__, viscoimpact=vi.__version__,
                commit=commit, cpus=os.cpu_count(), machine=platform.machine(),
                load_start=os.getloadavg())


# ---------------------------------------------------------------------------
# A. closed forms against the bare pass
# ---------------------------------------------------------------------------
def max_rel_diff(r1, r2):
    worst = 0.0
    for k in CHAR:
        a, b = np.asarray(r1[k]).reshape(-1), np.asarray(r2[k]).reshape(-1)
        fin = np.isfinite(a) & (a != 0)
        if not np.array_equal(a[~fin], b[~fin]):
            return float("inf")
        worst = max(worst, float(np.max(np.abs(b[fin] - a[fin]) / np.abs(a[fin]), initial=0.0)))
    return worst


def section_a(N, rounds, chunk):
    grid = kv_grid(N)
    N = len(grid["k"]) * len(grid["b"])
    a = np.random.default_rng(0).uniform(0.1, 1.0, N)
    K, B = (x.reshape(-1) for x in np.meshgrid(grid["k"], grid["b"], indexing="ij"))
    shape = (len(grid["k"]), len(grid["b"]))
    ckernel = c_prototype()
    fixed = dict(m=M_KG, v0=V0)

    def sweep_with(model, **kw):
        def run():
            with patched(**kw):
                return vi.sweep(model, grid=grid, fixed=fixed, chunk_size=chunk)
        return run

    def impact_alone(model):
        def run():
            r = vi.impact(model(K, B), M_KG, V0)
            return {n: getattr(r, n).reshape(shape) for n in sw.OUTPUTS}
        return run

    def kernel_alone(fn):
        def run():
            out = {n: np.empty(N) for n in CHAR}
            fn(K, B, M_KG, V0, out)
            return {n: v.reshape(shape) for n, v in out.items()}
        return run

    variants = {}
    for model in (vi.KelvinVoigt, vi.Maxwell):
        variants[model] = [
            ("library sweep", sweep_with(model)),
            ("library sweep, one kernel call per 2^14-case block",
             sweep_with(model, block=1 << 14)),
            ("vi.impact() on the N flat cases (no sweep)", impact_alone(model)),
            ("sweep machinery alone (stub kernel)", sweep_with(model, impact=stub_into))]
    if ckernel:
        variants[vi.KelvinVoigt] += [
            ("PROTOTYPE compiled C kernel, in sweep", sweep_with(vi.KelvinVoigt, impact=c_into)),
            ("PROTOTYPE compiled C kernel alone", kernel_alone(ckernel))]
    rows, check = {}, {}
    for r in range(rounds):
        for model, vs in variants.items():
            for label, run in vs:
                bw, bc = bare_pass(a)
                res, w, c = timed(run)
                rows.setdefault((model.__name__, label), []).append(
                    (N / w, N / c, bw / w, bc / c, N / bw, N / bc))
                if r == 0:
                    name = model.__name__
                    if label == "library sweep":
                        check[name] = res
                    elif label.startswith("vi.impact"):
                        check[f"{name}: sweep identical to vi.impact on the same cases"] = all(
                            np.array_equal(res[k], check[name][k], equal_nan=True)
                            for k in sw.OUTPUTS)
                    elif "2^14-case block" in label:
                        check[f"{name}: sweep identical whatever the block"] = identical(
                            res, check[name])
                    elif "C kernel" in label:
                        check[f"{name}, {label}: max relative difference"] = max_rel_diff(
                            check[name], res)
                del res
                gc.collect()
            print(f"  A round {r + 1}/{rounds} {model.__name__} done", flush=True)
    out = []
    for (name, label), v in rows.items():
        v = np.array(v)
        out.append(dict(model=name, variant=label, N=N, wall_rate=med(v[:, 0]),
                        cpu_rate=med(v[:, 1]), ratio_wall=med(v[:, 2]), ratio_cpu=med(v[:, 3]),
                        bare_wall_rate=med(v[:, 4]), bare_cpu_rate=med(v[:, 5])))
    checks = {k: v for k, v in check.items() if not isinstance(v, sw.SweepResult)}
    return out, checks


# ---------------------------------------------------------------------------
# E. the sweep against its kernel called directly, per chunk size (issue 17)
# ---------------------------------------------------------------------------
def section_e(N, rounds, chunks):
    """``vi.sweep`` of Kelvin--Voigt and Maxwell over a grid of ``N`` cases
    against the fused closed-form kernel (``viscoimpact.solvers.closed``, the
    function ``vi.impact`` calls) called directly on the same ``N`` flat
    cases (``k``, ``b`` arrays made beforehand, ``m``, ``v0`` floats), for
    each chunk size (one kernel call per chunk: ``sweep._BLOCK`` at least the
    chunk) and the default.  Interleaved rounds; ratio = direct time / sweep
    time (CPU) within the round; medians."""
    from viscoimpact.solvers import closed
    grid = kv_grid(N)
    N = len(grid["k"]) * len(grid["b"])
    K, B = (x.reshape(-1) for x in np.meshgrid(grid["k"], grid["b"], indexing="ij"))
    kernels = {vi.KelvinVoigt: closed.kelvin_voigt_characteristics,
               vi.Maxwell: closed.maxwell_characteristics}
    fixed = dict(m=M_KG, v0=V0)

    def sweep_at(model, chunk):
        def run():
            if chunk is None:
                return vi.sweep(model, grid=grid, fixed=fixed)
            with patched(block=max(chunk, sw._BLOCK)):
                return vi.sweep(model, grid=grid, fixed=fixed, chunk_size=chunk)
        return run
    rows = {}
    for r in range(rounds):
        for model, kern in kernels.items():
            _, _, cd = timed(lambda: kern(K, B, M_KG, V0))
            rows.setdefault((model.__name__, "kernel called directly"), []).append((N / cd, 1.0))
            for chunk in list(chunks) + [None]:
                _, _, cs = timed(sweep_at(model, chunk))
                label = "sweep, default chunk" if chunk is None else \
                    f"sweep, chunk 2^{chunk.bit_length() - 1}"
                rows.setdefault((model.__name__, label), []).append((N / cs, cd / cs))
                gc.collect()
        print(f"  E round {r + 1}/{rounds} done", flush=True)
    return [dict(model=name, variant=label, N=N, cpu_rate=med([v[0] for v in vals]),
                 ratio_cpu=med([v[1] for v in vals]))
            for (name, label), vals in rows.items()]


# ---------------------------------------------------------------------------
# F. the closed-form kernels alone against the bare pass (issue 17)
# ---------------------------------------------------------------------------
def section_f(N, rounds):
    """The fused closed forms of ``viscoimpact.solvers.closed`` alone, on the
    numpy blocks (``VISCOIMPACT_NO_NUMBA=1``, read per call) and on the
    compiled loop (the accelerator), and the PROTOTYPE C kernel (gcc, libmvec
    SIMD maths, -ffast-math), each against the bare pass
    ``np.exp(np.arctan(np.sqrt(a)))`` over the same ``N`` measured just before
    it (ratio = bare time / kernel time, CPU); the largest relative difference
    of each to the numpy blocks."""
    from viscoimpact import _accel
    from viscoimpact.solvers import closed
    grid = kv_grid(N)
    K, B = (x.reshape(-1) for x in np.meshgrid(grid["k"], grid["b"], indexing="ij"))
    N = K.size
    a = np.random.default_rng(0).uniform(0.1, 1.0, N)
    out = {q: np.empty(N) for q in CHAR}
    ck = c_prototype()

    def numpy_path(fn):
        def run():
            os.environ["VISCOIMPACT_NO_NUMBA"] = "1"
            try:
                fn(K, B, M_KG, V0, out=out)
            finally:
                del os.environ["VISCOIMPACT_NO_NUMBA"]
        return run
    variants = [("KelvinVoigt", "numpy blocks", numpy_path(closed.kelvin_voigt_characteristics)),
                ("Maxwell", "numpy blocks", numpy_path(closed.maxwell_characteristics))]
    if _accel.enabled():
        variants += [("KelvinVoigt", "compiled loop (numba)",
                      lambda: closed.kelvin_voigt_characteristics(K, B, M_KG, V0, out=out)),
                     ("Maxwell", "compiled loop (numba)",
                      lambda: closed.maxwell_characteristics(K, B, M_KG, V0, out=out))]
    if ck:
        variants.append(("KelvinVoigt", "PROTOTYPE C, libmvec SIMD, -ffast-math",
                         lambda: ck(K, B, M_KG, V0, out)))
    saved = os.environ.pop("VISCOIMPACT_NO_NUMBA", None)
    try:
        refs, diffs = {}, {}
        for model, label, run in variants:          # values, and warm-up (compilation)
            run()
            vals = {q: out[q].copy() for q in CHAR}
            if label == "numpy blocks":
                refs[model] = vals
            else:
                diffs[(model, label)] = max_rel_diff(refs[model], vals)
        rows = {}
        for r in range(rounds):
            for model, label, run in variants:
                bw, bc = bare_pass(a)
                _, w, c = timed(run)
                rows.setdefault((model, label), []).append((N / c, bc / c, N / bc))
            print(f"  F round {r + 1}/{rounds} done", flush=True)
    finally:
        if saved is not None:
            os.environ["VISCOIMPACT_NO_NUMBA"] = saved
    return [dict(model=m, variant=lab, N=N, cpu_rate=med([v[0] for v in vals]),
                 ratio_cpu=med([v[1] for v in vals]), bare_cpu_rate=med([v[2] for v in vals]),
                 max_rel_diff_to_numpy=diffs.get((m, lab), 0.0))
            for (m, lab), vals in rows.items()]


def report_f(F):
    lines = ["F. the closed-form kernels alone against the bare pass "
             "`np.exp(np.arctan(np.sqrt(a)))` over the same N (ratio = bare time / kernel "
             "time, CPU, median of interleaved rounds)", "",
             "| model | kernel | N | kernel (CPU) | bare (CPU) | ratio to the bare pass "
             "| max rel. diff. to the numpy blocks |", "|---|---|---:|---:|---:|---:|---:|"]
    for r in F:
        lines.append(f"| {r['model']} | {r['variant']} | {r['N']:.3g} | {fmt_rate(r['cpu_rate'])} "
                     f"| {fmt_rate(r['bare_cpu_rate'])} | {r['ratio_cpu']:.3f} "
                     f"| {r['max_rel_diff_to_numpy']:.1e} |")
    return "\n".join(lines)


def report_e(E, default_chunk):
    lines = ["E. sweep against its kernel called directly over the same N (ratio = kernel "
             f"time / sweep time, CPU, median of interleaved rounds); default chunk "
             f"2^{default_chunk.bit_length() - 1}", "",
             "| model | variant | N | rate (CPU) | ratio to the kernel |", "|---|---|---:|---:|---:|"]
    for r in E:
        lines.append(f"| {r['model']} | {r['variant']} | {r['N']:.3g} | {fmt_rate(r['cpu_rate'])} "
                     f"| {r['ratio_cpu']:.3f} |")
    return "\n".join(lines)


# ---------------------------------------------------------------------------
# B. standard solid and Prony
# ---------------------------------------------------------------------------
def sls_samples(N, seed=1):
    rng = np.random.default_rng(seed)
    k0 = 10 ** rng.uniform(5, 7, N)
    return dict(k0=k0, kinf=k0 * rng.uniform(0.05, 0.95, N), tau=10 ** rng.uniform(-5, -2, N))


def prony_samples(N, seed=2):
    rng = np.random.default_rng(seed)
    k1 = 10 ** rng.uniform(5, 7, N)
    return dict(kinf=k1 * rng.uniform(0.05, 0.5, N), k1=k1, k2=k1 * rng.uniform(0.1, 1.0, N),
                tau1=10 ** rng.uniform(-5, -3, N), tau2=10 ** rng.uniform(-3, -2, N))


def section_b(N, chunk):
    a = np.random.default_rng(0).uniform(0.1, 1.0, N)
    out = []
    cases = [("StandardSolid", vi.StandardSolid, sls_samples(N), dict()),
             ("StandardSolid", vi.StandardSolid, sls_samples(N), dict(engine="processes",
                                                                       workers=2)),
             ("Prony (2 branches + kinf)", two_branch, prony_samples(N), dict())]
    for name, model, s, kw in cases:
        bw, bc = bare_pass(a)
        _, w, c = timed(lambda: vi.sweep(model, samples=s, fixed=dict(m=M_KG, v0=V0),
                                         chunk_size=chunk, **kw))
        label = kw.get("engine", "numpy") + (f", {kw['workers']} workers" if "workers" in kw else "")
        # a process pool's CPU time is in its children: only the wall rate is meaningful
        cpu = N / c if "workers" not in kw else float("nan")
        out.append(dict(model=name, variant=label, N=N, wall_rate=N / w, cpu_rate=cpu,
                        ratio_wall=bw / w, ratio_cpu=bc / c if "workers" not in kw else float("nan"),
                        bare_wall_rate=N / bw, bare_cpu_rate=N / bc))
        print(f"  B {name} {label} done", flush=True)
    return out


# ---------------------------------------------------------------------------
# C. dask on a LocalCluster
# ---------------------------------------------------------------------------
def section_c(N_kv, N_sls, chunk):
    import logging

    import dask
    from distributed import Client, LocalCluster
    logging.getLogger("distributed").setLevel(logging.ERROR)
    out = dict()
    t0 = time.perf_counter()
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=":0") as cluster, Client(cluster) as client:
        out["startup_s"] = time.perf_counter() - t0
        client.run(lambda: __import__("viscoimpact"))           # warm the workers
        rows = []
        grid = kv_grid(N_kv)
        n_kv = len(grid["k"]) * len(grid["b"])
        kw = dict(grid=grid, fixed=dict(m=M_KG, v0=V0), chunk_size=chunk)
        ref, w_np, _ = timed(lambda: vi.sweep(vi.KelvinVoigt, **kw))
        res, w_dk, _ = timed(lambda: vi.sweep(vi.KelvinVoigt, engine="dask", client=client, **kw))
        same = identical(ref, res)
        del res
        gc.collect()

        def reduce_on_cluster():
            lazy = vi.sweep(vi.KelvinVoigt, engine="dask", **kw)
            return dask.compute(lazy["max_force"].max(), lazy["rebound"].sum())
        (fmax, nreb), w_red, _ = timed(reduce_on_cluster)
        same_red = (float(fmax) == float(ref["max_force"].max())
                    and int(nreb) == int(ref["rebound"].sum()))
        n_chunks = -(-n_kv // chunk)
        rows.append(dict(model="KelvinVoigt", N=n_kv, chunks=n_chunks, numpy_s=w_np,
                         dask_gather_s=w_dk, dask_reduce_s=w_red, identical=same,
                         reduction_identical=same_red))
        del ref
        gc.collect()
        print("  C KelvinVoigt done", flush=True)
        s = sls_samples(N_sls, seed=3)
        c2 = 1 << 14
        kw = dict(samples=s, fixed=dict(m=M_KG, v0=V0), chunk_size=c2)
        ref, w_np, _ = timed(lambda: vi.sweep(vi.StandardSolid, **kw))
        res, w_dk, _ = timed(lambda: vi.sweep(vi.StandardSolid, engine="dask", client=client, **kw))
        rows.append(dict(model="StandardSolid", N=N_sls, chunks=-(-N_sls // c2), numpy_s=w_np,
                         dask_gather_s=w_dk, dask_reduce_s=float("nan"),
                         identical=identical(ref, res), reduction_identical=None))
        print("  C StandardSolid done", flush=True)
    out["rows"] = rows
    return out


# ---------------------------------------------------------------------------
# D. memory: one subprocess per N
# ---------------------------------------------------------------------------
def _hwm_kb():
    """Peak resident set of this process image [KiB]: VmHWM of
    /proc/self/status (ru_maxrss would include the parent's RSS, since
    Linux carries it across fork + exec)."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1])
    except OSError:  # pragma: no cover - not Linux
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss


MEM_CHUNK = 1 << 16


def mem_child(mode, N, directory, trace):
    grid = kv_grid(N)
    n = len(grid["k"]) * len(grid["b"])
    kw = dict(grid=grid, fixed=dict(m=M_KG, v0=V0), chunk_size=MEM_CHUNK)
    import dask  # noqa: F401  (imported before the baseline in every mode)
    import dask.array  # noqa: F401
    base = _hwm_kb()
    if trace:
        import tracemalloc
        tracemalloc.start()
    t = time.perf_counter()
    if mode == "numpy, out=DIR":
        r = vi.sweep(vi.KelvinVoigt, out=directory, **kw)
        check = float(r["max_force"][-1, -1])
    elif mode == "dask reduction":
        r = vi.sweep(vi.KelvinVoigt, engine="dask", **kw)
        check = float(dask.compute(r["max_force"].max(), scheduler="threads")[0])
    else:
        r = vi.sweep(vi.KelvinVoigt, **kw)
        check = float(r["max_force"].max())
    dt = time.perf_counter() - t
    traced = tracemalloc.get_traced_memory()[1] if trace else None
    print(json.dumps(dict(mode=mode, N=n, baseline_kb=base, hwm_kb=_hwm_kb(),
                          traced_peak_bytes=traced, seconds=dt, check=check)))


def section_d(Ns):
    out = []
    for mode in ("numpy, out=DIR", "dask reduction", "numpy, in memory"):
        for N in Ns:
            row = {}
            for trace in (0, 1):      # tracemalloc slows the run: RSS and time without it
                for attempt in range(3):    # the work tree is shared: retry a failed import
                    d = tempfile.mkdtemp(prefix="bench_sweep_")
                    try:
                        p = subprocess.run([sys.executable, os.path.abspath(__file__),
                                            "--_memchild", mode, str(N), d, str(trace)],
                                           capture_output=True, text=True)
                    finally:
                        shutil.rmtree(d, ignore_errors=True)
                    if p.returncode == 0:
                        break
                    print(f"  D child failed (attempt {attempt + 1}): {p.stderr[-300:]}",
                          flush=True)
                    time.sleep(5)
                else:
                    raise RuntimeError(f"memory child {mode} N={N} failed")
                r = json.loads(p.stdout.strip().splitlines()[-1])
                if trace:
                    row["traced_peak_bytes"] = r["traced_peak_bytes"]
                else:
                    row.update(r)
            out.append(row)
            print(f"  D {mode} N={N} done", flush=True)
    return out


# ---------------------------------------------------------------------------
def report(info, A, A_id, B, C, D):
    lines = []
    p = lines.append
    p(f"date {info['date']}  commit {info['commit']}  command `{info['command']}`")
    p(f"python {info['python']}, numpy {info['numpy']}, scipy {info['scipy']}, dask "
      f"{info['dask']}, distributed {info['distributed']}; {info['cpus']} CPUs "
      f"({info['machine']}), load average at start {info['load_start'][0]:.1f}, "
      f"at end {info['load_end'][0]:.1f}")
    p("")
    p("A/B. sweep throughput against the bare pass `np.exp(np.arctan(np.sqrt(a)))` "
      "over the same N (measured just before; ratio = sweep rate / bare rate)")
    p("")
    p("| model | variant | N | sweep (wall) | sweep (CPU) | bare (wall) | bare (CPU) "
      "| ratio (wall) | ratio (CPU) |")
    p("|---|---|---:|---:|---:|---:|---:|---:|---:|")
    for r in A + B:
        cpu = fmt_rate(r["cpu_rate"]) if np.isfinite(r["cpu_rate"]) else "–"
        rc = f"{r['ratio_cpu']:.3f}" if np.isfinite(r["ratio_cpu"]) else "–"
        p(f"| {r['model']} | {r['variant']} | {r['N']:.2g} | {fmt_rate(r['wall_rate'])} | {cpu} "
          f"| {fmt_rate(r['bare_wall_rate'])} | {fmt_rate(r['bare_cpu_rate'])} "
          f"| {r['ratio_wall']:.3f} | {rc} |")
    p("")
    for k, v in A_id.items():
        p(f"- {k}: {v:.2e}" if isinstance(v, float) else f"- {k}: {v}")
    p("")
    p(f"C. dask, LocalCluster of 2 worker processes x 1 thread (startup "
      f"{C['startup_s']:.1f} s, not included), against the single-process path")
    p("")
    p("| model | N | chunks | single process | dask, gathered | dask / single "
      "| dask, reduced on cluster | identical to the last bit |")
    p("|---|---:|---:|---:|---:|---:|---:|---|")
    for r in C["rows"]:
        red = f"{r['dask_reduce_s']:.2f} s" if np.isfinite(r["dask_reduce_s"]) else "–"
        ident = str(r["identical"]) + ("" if r["reduction_identical"] is None
                                       else f" (reduction: {r['reduction_identical']})")
        p(f"| {r['model']} | {r['N']:.2g} | {r['chunks']} | {r['numpy_s']:.2f} s "
          f"| {r['dask_gather_s']:.2f} s | {r['dask_gather_s'] / r['numpy_s']:.2f} | {red} "
          f"| {ident} |")
    p("")
    p("D. peak memory, one subprocess per N (Kelvin-Voigt grid, chunk 2^16); peak RSS = "
      "VmHWM; baseline = VmHWM after imports and inputs, before the sweep; tracemalloc peak "
      "in a second run")
    p("")
    p("| mode | N | baseline RSS | peak RSS | peak - baseline | tracemalloc peak | time |")
    p("|---|---:|---:|---:|---:|---:|---:|")
    for r in D:
        p(f"| {r['mode']} | {r['N']:.2g} | {r['baseline_kb'] / 1024:.0f} MiB "
          f"| {r['hwm_kb'] / 1024:.0f} MiB | {(r['hwm_kb'] - r['baseline_kb']) / 1024:.0f} MiB "
          f"| {r['traced_peak_bytes'] / 2**20:.1f} MiB | {r['seconds']:.1f} s |")
    return "\n".join(lines)


def inspect_default_chunk():
    import inspect
    return inspect.signature(vi.sweep).parameters["chunk_size"].default


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="N / 10 everywhere, 2 rounds")
    ap.add_argument("--rounds", type=int, default=None)
    ap.add_argument("--json", default=None, help="write every number to this file")
    ap.add_argument("--_memchild", nargs=4, help=argparse.SUPPRESS)
    ap.add_argument("--chunks-only", action="store_true",
                    help="only section E (the sweep against its kernel, per chunk size)")
    ap.add_argument("--closed-only", action="store_true",
                    help="only section F (the closed-form kernels against the bare pass)")
    args = ap.parse_args()
    if args._memchild:
        mode, N, d, trace = args._memchild
        mem_child(mode, int(N), d, int(trace))
        return
    scale = 10 if args.quick else 1
    rounds = args.rounds or (2 if args.quick else 3)
    chunk = inspect_default_chunk()
    info = env_info()
    print(f"viscoimpact sweep benchmark ({'quick' if args.quick else 'full'}), "
          f"{info['date']}", flush=True)
    if args.closed_only:
        F = section_f((1 << 22) // scale, rounds + 2)
        info["load_end"] = os.getloadavg()
        print()
        print(report_f(F))
        if args.json:
            with open(args.json, "w") as f:
                json.dump(dict(info=info, F=F), f, indent=1, default=str)
        return
    chunks = [1 << p for p in range(12, 21, 2)]
    E = section_e((1 << 22) // scale, rounds + 2, chunks)
    if args.chunks_only:
        info["load_end"] = os.getloadavg()
        text = report_e(E, inspect_default_chunk())
        print()
        print(text)
        if args.json:
            with open(args.json, "w") as f:
                json.dump(dict(info=info, E=E), f, indent=1, default=str)
        return
    A, A_id = section_a(10 ** 7 // scale, rounds, chunk)
    B = section_b(10 ** 6 // scale, 1 << 14)
    C = section_c(10 ** 7 // scale, 2 * 10 ** 5 // scale, chunk)
    D = section_d([10 ** 6 // scale, 10 ** 7 // scale])
    info["load_end"] = os.getloadavg()
    F = section_f((1 << 22) // scale, rounds + 2)
    text = (report(info, A, A_id, B, C, D) + "\n\n" + report_e(E, inspect_default_chunk())
            + "\n\n" + report_f(F))
    print()
    print(text)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(dict(info=info, A=A, A_identical=A_id, B=B, C=C, D=D, E=E, F=F), f, indent=1,
                      default=str)


if __name__ == "__main__":
    main()
