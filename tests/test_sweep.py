"""Parameter sweeps and Monte Carlo (``viscoimpact.sweep``).

* a sweep is the library's ``impact`` applied case by case: every output
  equals ``vi.impact`` on the broadcast parameters, to the last bit, for a
  grid and for samples, whatever the chunk size;
* the engines agree to the last bit: single process, process pool, lazy dask
  arrays and a ``distributed`` LocalCluster with two workers (by client and
  by scheduler address), in memory and with ``out=DIR`` files;
* the labels: xarray for grids, pandas for samples;
* Monte Carlo against a case whose output distribution is known exactly
  (Kelvin--Voigt: ``x_m = c v0`` at fixed ``k, b, m``): means and standard
  deviations, the n^(-1/2) decay of the error of the mean over several n and
  seeds, the honesty of the reported standard error and the coverage of the
  reported 95 % interval.
"""

from __future__ import annotations

import logging

import numpy as np
import pytest

import viscoimpact as vi
from viscoimpact.sweep import OUTPUTS

CHAR = tuple(vi.CHARACTERISTICS)


def _same(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True)


def assert_identical(r1, r2):
    for k in OUTPUTS:
        assert _same(r1[k], r2[k]), k


# module-level builders: they must pickle to worker processes
AREA = np.pi * 2.5e-3 ** 2


def layer(p):
    """Kelvin--Voigt layer from modulus E [Pa], viscosity B [Pa s] and thickness h [m]."""
    return vi.KelvinVoigt(k=p["E"] * AREA / p["h"], b=p["B"] * AREA / p["h"])


def two_branch(p):
    return vi.Prony(p["kinf"], [p["k1"], p["k2"]], [p["tau1"], p["tau2"]])


SLS_GRID = dict(k0=[2e5, 1e6], kinf=[2e4, 1.5e5], tau=np.geomspace(1e-4, 3e-2, 9))
KV_GRID = dict(k=np.geomspace(1e4, 1e7, 9), b=np.geomspace(0.5, 3e3, 8), v0=[0.3, 1.0, 2.5])


# ---------------------------------------------------------------------------
# a sweep is impact() case by case
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("model,grid", [(vi.KelvinVoigt, KV_GRID), (vi.Maxwell, KV_GRID),
                                        (vi.StandardSolid, SLS_GRID)])
def test_grid_equals_impact_on_mesh(model, grid):
    fixed = dict(m=0.1) if "v0" in grid else dict(m=0.1, v0=1.0)
    r = vi.sweep(model, grid=grid, fixed=fixed, chunk_size=37)
    mesh = dict(zip(grid, np.meshgrid(*map(np.asarray, grid.values()), indexing="ij")))
    m_kw = {k: mesh[k] for k in grid if k != "v0"}
    ref = vi.impact(model(**m_kw), 0.1, mesh.get("v0", 1.0))
    assert r.kind == "grid" and r.dims == tuple(grid)
    assert r.shape == tuple(len(v) for v in grid.values()) and r.size == np.prod(r.shape)
    for k in CHAR:
        assert _same(r[k], np.broadcast_to(getattr(ref, k), r.shape)), k
    assert r["rebound"].dtype == bool
    assert np.array_equal(r["rebound"], np.isfinite(r["duration"]))


def test_samples_equal_impact_with_builder_and_drop_height():
    rng = np.random.default_rng(0)
    n = 500
    s = dict(E=rng.uniform(50e6, 100e6, n), h=rng.uniform(0.3e-3, 0.7e-3, n),
             h0=rng.uniform(0.025, 0.1, n))
    r = vi.sweep(layer, samples=s, fixed=dict(B=5e3, m=0.1), chunk_size=64)
    ref = vi.impact(layer(dict(E=s["E"], h=s["h"], B=5e3)), 0.1, h0=s["h0"],
                    g=vi.STANDARD_GRAVITY)
    for k in CHAR:
        assert _same(r[k], getattr(ref, k)), k
    assert r.fixed["g"] == vi.STANDARD_GRAVITY     # h0 without g: standard gravity
    assert r.dims == ("sample",) and r.shape == (n,)


def test_sweep_mass_velocity_and_gravity():
    grid = dict(m=[0.05, 0.1, 0.5], g=[0.0, 9.80665], v0=[0.5, 1.5])
    r = vi.sweep(vi.StandardSolid, grid=grid, fixed=dict(k0=1e6, kinf=2e5, tau=1e-3))
    for i, m in enumerate(grid["m"]):
        for j, g in enumerate(grid["g"]):
            for l, v0 in enumerate(grid["v0"]):
                ref = vi.impact(vi.StandardSolid(1e6, 2e5, 1e-3), m, v0, g=g)
                for k in CHAR:
                    assert _same(r[k][i, j, l], getattr(ref, k)), (k, m, g, v0)


@pytest.mark.parametrize("model,grid", [(vi.KelvinVoigt, KV_GRID), (vi.StandardSolid, SLS_GRID)])
def test_results_do_not_depend_on_chunk_size(model, grid):
    fixed = dict(m=0.1) if "v0" in grid else dict(m=0.1, v0=1.0)
    ref = vi.sweep(model, grid=grid, fixed=fixed, chunk_size=1 << 20)
    for cs in (1, 5, 64):
        assert_identical(vi.sweep(model, grid=grid, fixed=fixed, chunk_size=cs), ref)


def test_prony_sweep_with_callable_builder():
    rng = np.random.default_rng(1)
    n = 200
    s = dict(kinf=rng.uniform(1e4, 1e5, n), k1=rng.uniform(1e5, 1e6, n),
             k2=rng.uniform(1e5, 1e6, n), tau1=10 ** rng.uniform(-4, -3, n),
             tau2=10 ** rng.uniform(-3, -2, n))
    r = vi.sweep(two_branch, samples=s, fixed=dict(m=0.1, v0=1.0), chunk_size=50)
    ref = vi.impact(two_branch(s), 0.1, 1.0)
    for k in CHAR:
        assert _same(r[k], getattr(ref, k)), k


# ---------------------------------------------------------------------------
# outputs on disk, labels, progress
# ---------------------------------------------------------------------------
def test_out_dir_files_equal_in_memory(tmp_path):
    ref = vi.sweep(vi.KelvinVoigt, grid=KV_GRID, fixed=dict(m=0.1), chunk_size=50)
    r = vi.sweep(vi.KelvinVoigt, grid=KV_GRID, fixed=dict(m=0.1), chunk_size=50, out=tmp_path)
    assert_identical(r, ref)
    for k in OUTPUTS:
        assert isinstance(r[k], np.memmap)
        on_disk = np.load(tmp_path / f"{k}.npy")
        assert _same(on_disk, ref[k])
    assert r["rebound"].dtype == bool
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(f"{k}.npy" for k in OUTPUTS)


def test_out_dir_failed_sweep_leaves_no_result(tmp_path, monkeypatch):
    """A sweep that fails part way used to leave full-size .npy files, zeros
    where it had not reached, that looked like a complete result (issue 8)."""
    vi.sweep(vi.KelvinVoigt, grid=KV_GRID, fixed=dict(m=0.1), chunk_size=50, out=tmp_path)
    import importlib
    sw = importlib.import_module("viscoimpact.sweep")    # (vi.sweep is the function)
    real, calls = sw._evaluate_into, []

    def failing(*a):
        calls.append(1)
        if len(calls) == 3:
            raise MemoryError("the machine ran out of memory")
        return real(*a)
    monkeypatch.setattr(sw, "_evaluate_into", failing)
    with pytest.raises(MemoryError):
        vi.sweep(vi.KelvinVoigt, grid=KV_GRID, fixed=dict(m=0.1), chunk_size=50, out=tmp_path)
    assert len(calls) == 3
    assert list(tmp_path.iterdir()) == []        # neither the new nor the stale outputs


def test_out_dir_that_cannot_be_created(tmp_path):
    (tmp_path / "f").write_text("a file")
    with pytest.raises(ValueError, match="out: cannot"):
        vi.sweep(vi.KelvinVoigt, grid=KV_GRID, fixed=dict(m=0.1), out=tmp_path / "f" / "x")


def test_labels_xarray_for_grids_pandas_for_samples():
    r = vi.sweep(vi.KelvinVoigt, grid=KV_GRID, fixed=dict(m=0.1))
    ds = r.to_xarray()
    assert tuple(ds["max_force"].dims) == ("k", "b", "v0")
    assert ds.attrs["m"] == 0.1 and ds["max_force"].attrs["units"] == "N"
    sel = ds["max_force"].sel(v0=1.0, k=KV_GRID["k"][3]).values
    assert _same(sel, r["max_force"][3, :, 1])
    df = r.to_pandas()
    assert len(df) == r.size and list(df.columns[:3]) == ["k", "b", "v0"]
    row = df.iloc[3 * 8 * 3 + 5 * 3 + 2]
    assert row["k"] == KV_GRID["k"][3] and row["b"] == KV_GRID["b"][5] and row["v0"] == 2.5
    assert row["duration"] == r["duration"][3, 5, 2]

    rng = np.random.default_rng(2)
    s = dict(k=rng.uniform(1e5, 1e6, 40), b=rng.uniform(5, 50, 40))
    rs = vi.sweep(vi.KelvinVoigt, samples=s, fixed=dict(m=0.1, v0=1.0))
    df = rs.to_pandas()
    assert len(df) == 40 and _same(df["k"].to_numpy(), s["k"])
    assert _same(df["max_force"].to_numpy(), rs["max_force"])
    dss = rs.to_xarray()
    assert dss["duration"].dims == ("sample",) and "k" in dss.coords


def test_progress_bar(capsys):
    vi.sweep(vi.KelvinVoigt, grid=KV_GRID, fixed=dict(m=0.1), chunk_size=20, progress=True)
    err = capsys.readouterr().err
    assert "216" in err and "case" in err


# ---------------------------------------------------------------------------
# engines agree to the last bit
# ---------------------------------------------------------------------------
def test_process_pool_identical():
    ref = vi.sweep(vi.StandardSolid, grid=SLS_GRID, fixed=dict(m=0.1, v0=1.0), chunk_size=7)
    r = vi.sweep(vi.StandardSolid, grid=SLS_GRID, fixed=dict(m=0.1, v0=1.0), chunk_size=7,
                 engine="processes", workers=2)
    assert_identical(r, ref)


def test_dask_lazy_identical(tmp_path):
    pytest.importorskip("dask")
    ref = vi.sweep(vi.StandardSolid, grid=SLS_GRID, fixed=dict(m=0.1, v0=1.0), chunk_size=7)
    r = vi.sweep(vi.StandardSolid, grid=SLS_GRID, fixed=dict(m=0.1, v0=1.0), chunk_size=7,
                 engine="dask")
    assert hasattr(r["max_force"], "dask")              # lazy until computed
    assert r["max_force"].shape == ref.shape
    peak = float(r["max_force"].max().compute(scheduler="threads"))
    assert peak == ref["max_force"].max()
    assert_identical(r.compute(scheduler="threads"), ref)
    rf = vi.sweep(vi.StandardSolid, grid=SLS_GRID, fixed=dict(m=0.1, v0=1.0), chunk_size=7,
                  engine="dask", out=tmp_path)
    assert_identical(rf, ref)


@pytest.fixture(scope="module")
def cluster():
    distributed = pytest.importorskip("distributed")
    logging.getLogger("distributed").setLevel(logging.ERROR)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=":0") as cl:
        with distributed.Client(cl, set_as_default=False) as client:
            yield cl, client
        assert client.status == "closed"


def test_local_cluster_identical(cluster, tmp_path):
    cl, client = cluster
    assert len(client.scheduler_info()["workers"]) == 2
    # a numerically solved (exact + event search) model and a closed form,
    # a grid and samples with a callable builder
    ref = vi.sweep(vi.StandardSolid, grid=SLS_GRID, fixed=dict(m=0.1, v0=1.0), chunk_size=5)
    r = vi.sweep(vi.StandardSolid, grid=SLS_GRID, fixed=dict(m=0.1, v0=1.0), chunk_size=5,
                 engine="dask", client=client)
    assert_identical(r, ref)
    rng = np.random.default_rng(3)
    s = dict(E=rng.uniform(50e6, 100e6, 300), h=rng.uniform(0.3e-3, 0.7e-3, 300))
    kw = dict(samples=s, fixed=dict(B=5e3, m=0.1, v0=1.0), chunk_size=32)
    assert_identical(vi.sweep(layer, engine="dask", client=client, **kw), vi.sweep(layer, **kw))
    # by scheduler address (the sweep opens and closes its own client), to files
    ra = vi.sweep(vi.StandardSolid, grid=SLS_GRID, fixed=dict(m=0.1, v0=1.0), chunk_size=5,
                  engine="dask", client=cl.scheduler_address, out=tmp_path)
    assert_identical(ra, ref)
    assert isinstance(ra["duration"], np.memmap)
    # Monte Carlo on the cluster: the same draws, the same numbers
    mc_kw = dict(distributions={"h": ("normal", 0.5e-3, 0.11e-3)}, n=500, seed=4,
                 fixed=dict(E=75e6, B=5e3, m=0.1, v0=1.0), chunk_size=128)
    m1 = vi.monte_carlo(layer, engine="dask", client=client, **mc_kw)
    m2 = vi.monte_carlo(layer, **mc_kw)
    assert_identical(m1.samples, m2.samples)


# ---------------------------------------------------------------------------
# input checks
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("kwargs,match", [
    (dict(), "exactly one of grid and samples"),
    (dict(grid=dict(k=[1e5]), samples=dict(k=[1e5])), "exactly one of grid and samples"),
    (dict(grid=dict(q=[1.0]), fixed=dict(b=1.0, m=0.1, v0=1.0)), "unknown parameter 'q'"),
    (dict(grid=dict(k=[1e5]), fixed=dict(b=1.0, v0=1.0)), "impactor mass m"),
    (dict(grid=dict(k=[1e5]), fixed=dict(b=1.0, m=0.1, v0=1.0, h0=0.1)), "one of v0 and h0"),
    (dict(grid=dict(k=[1e5]), fixed=dict(b=1.0, m=0.1)), "one of v0 and h0"),
    (dict(samples=dict(k=[1e5, 2e5], b=[1.0]), fixed=dict(m=0.1, v0=1.0)), "same length"),
    (dict(grid=dict(k=[[1e5]]), fixed=dict(b=1.0, m=0.1, v0=1.0)), "1-D"),
    (dict(grid=dict(k=[]), fixed=dict(b=1.0, m=0.1, v0=1.0)), "non-empty"),
    (dict(grid=dict(k=[1e5]), fixed=dict(k=1e5, b=1.0, m=0.1, v0=1.0)), "both swept and fixed"),
    (dict(grid=dict(k=[1e5]), fixed=dict(b=1.0, m=0.1, v0=1.0), chunk_size=0), "chunk_size"),
    (dict(grid=dict(k=[1e5]), fixed=dict(b=1.0, m=0.1, v0=1.0), engine="gpu"), "engine"),
    (dict(grid=dict(k=[1e5]), fixed=dict(b=1.0, m=0.1, v0=1.0), client="tcp://x:1"),
     "engine='dask'"),
])
def test_input_errors(kwargs, match):
    with pytest.raises(ValueError, match=match):
        vi.sweep(vi.KelvinVoigt, **kwargs)


def test_invalid_parameter_value_is_reported():
    with pytest.raises(ValueError, match="b must be > 0"):
        vi.sweep(vi.KelvinVoigt, grid=dict(b=[1.0, -1.0]), fixed=dict(k=1e5, m=0.1, v0=1.0))


# ---------------------------------------------------------------------------
# Monte Carlo against an exactly known distribution
# ---------------------------------------------------------------------------
# Kelvin--Voigt without gravity: x_m = (v0/omega0) exp(-eta A(eta)) is linear
# in v0 at fixed k, b, m, so for v0 ~ N(mu, sd) x_m ~ N(c mu, c sd) exactly.
KV = dict(k=4e5, b=60.0, m=0.1)
MU, SD = 1.2, 0.15                 # P(v0 <= 0) ~ 1e-15: no truncation effect


def _c():
    return float(vi.impact(vi.KelvinVoigt(KV["k"], KV["b"]), KV["m"], 1.0).max_displacement)


def _mc(n, seed, dist=("normal", MU, SD)):
    return vi.monte_carlo(vi.KelvinVoigt, {"v0": dist}, n=n, seed=seed, fixed=KV)


def test_monte_carlo_known_mean_and_std():
    c = _c()
    n = 200_000
    s = _mc(n, 11).summary()["max_displacement"]
    assert s["n"] == n
    assert abs(s["mean"] - c * MU) < 4 * c * SD / np.sqrt(n)
    # sd of the sample sd of a normal: sd / sqrt(2 (n-1))
    assert abs(s["std"] - c * SD) < 4 * c * SD / np.sqrt(2 * n)
    # percentiles of the distribution: the exact normal quantiles, within 4 sd
    # of a sample quantile, sqrt(p (1-p) / n) / density
    for q, z in ((2.5, -1.959963984540054), (50.0, 0.0), (97.5, 1.959963984540054)):
        p = q / 100
        sd_q = np.sqrt(p * (1 - p) / n) / (np.exp(-z * z / 2) / np.sqrt(2 * np.pi)) * c * SD
        assert abs(s[f"p{q:g}"] - c * (MU + z * SD)) < 4 * sd_q, q
    # the time of maximum displacement does not depend on v0: zero spread
    t = _mc(1000, 1).summary()["time_of_max_displacement"]
    assert t["std"] < 1e-12 * t["mean"]


@pytest.mark.parametrize("dist,mean", [
    (("uniform", 0.5, 2.0), 1.25),
    (("lognormal", 1.0, 0.3), np.exp(0.3 ** 2 / 2)),
])
def test_monte_carlo_other_distributions(dist, mean):
    c = _c()
    n = 100_000
    s = _mc(n, 5, dist).summary()["max_displacement"]
    assert abs(s["mean"] - c * mean) < 4 * s["sem"]


def test_monte_carlo_scipy_and_user_samples():
    stats = pytest.importorskip("scipy.stats")
    c = _c()
    a = _mc(1000, 7, stats.norm(MU, SD))
    assert a.n == 1000
    user = list(np.random.default_rng(8).normal(MU, SD, 333))       # a plain list
    b = vi.monte_carlo(vi.KelvinVoigt, {"v0": user}, n=10, seed=0, fixed=KV)
    assert b.n == 333
    assert np.allclose(b["max_displacement"], c * np.asarray(user), rtol=1e-14)
    assert _same(b["v0"], np.asarray(user))


def test_monte_carlo_error_of_mean_decays_as_inverse_sqrt_n():
    c = _c()
    ns = np.array([100, 1000, 10_000, 100_000])
    seeds = range(40)
    rms, sem = [], []
    for n in ns:
        res = [_mc(int(n), 1000 * int(n) + s).summary()["max_displacement"] for s in seeds]
        err = np.array([r["mean"] for r in res]) - c * MU
        rms.append(np.sqrt(np.mean(err ** 2)))
        sem.append(np.mean([r["sem"] for r in res]))
    rms, sem = np.array(rms), np.array(sem)
    theory = c * SD / np.sqrt(ns)
    # the error has the size the theory says, at every n (40 seeds: +-11 %)
    assert np.all(np.abs(rms / theory - 1) < 0.35), rms / theory
    # the slope of log error vs log n is -1/2
    slope = np.polyfit(np.log(ns), np.log(rms), 1)[0]
    assert abs(slope + 0.5) < 0.1, slope
    # the reported standard error is the true one
    assert np.all(np.abs(sem / theory - 1) < 0.05), sem / theory


def test_monte_carlo_95_interval_coverage():
    c = _c()
    reps, n = 400, 400
    hits = 0
    for seed in range(reps):
        s = _mc(n, 50_000 + seed).summary()["max_displacement"]
        hits += s["ci95_low"] <= c * MU <= s["ci95_high"]
    coverage = hits / reps
    # binomial sd of the coverage estimate: sqrt(0.95 * 0.05 / 400) = 0.011
    assert 0.92 <= coverage <= 0.98, coverage


def test_monte_carlo_reproducible_and_truncated():
    a, b = _mc(2000, 3), _mc(2000, 3)
    assert_identical(a.samples, b.samples)
    assert not np.array_equal(a["v0"], _mc(2000, 4)["v0"])
    # a normal with much mass below zero: non-positive draws are redrawn
    t = vi.monte_carlo(vi.KelvinVoigt, {"v0": ("normal", 0.1, 0.1)}, n=5000, seed=1, fixed=KV)
    assert np.all(t["v0"] > 0)
    assert 0.1 < t.samples.fixed["_redrawn"]["v0"] < 0.22     # P(N(0.1, 0.1) <= 0) = 0.159
    with pytest.raises(ValueError, match="unknown distribution"):
        vi.monte_carlo(vi.KelvinVoigt, {"v0": ("cauchy", 1.0, 1.0)}, n=10, fixed=KV)


def test_monte_carlo_summary_extra_and_table():
    mc = vi.monte_carlo(layer, {"h": ("normal", 0.5e-3, 0.11e-3)}, n=4000, seed=0,
                        fixed=dict(E=75e6, B=5e3, m=0.1, v0=1.0))
    sigma = mc["max_force"] / AREA / 1e6
    s = mc.summary(extra={"sigma_max_MPa": sigma, "eps_max": mc["max_displacement"] / mc["h"]})
    assert set(s) == set(CHAR) | {"sigma_max_MPa", "eps_max", "rebound"}
    assert s["rebound"]["mean"] == 1.0
    assert s["sigma_max_MPa"]["p2.5"] < s["sigma_max_MPa"]["p50"] < s["sigma_max_MPa"]["p97.5"]
    df = mc.to_pandas(extra={"sigma_max_MPa": sigma})
    assert {"mean", "std", "sem", "ci95_low", "ci95_high", "p2.5", "p50", "p97.5"} <= set(df.columns)
    with pytest.raises(ValueError, match="shape"):
        mc.summary(extra={"bad": sigma[:10]})


def test_monte_carlo_no_rebound_statistics():
    # Maxwell with zeta >= 1 never rebounds: duration inf, excluded (n = 0)
    mc = vi.monte_carlo(vi.Maxwell, {"v0": ("uniform", 0.5, 1.0)}, n=100, seed=0,
                        fixed=dict(k=1e5, b=10.0, m=1.0))
    s = mc.summary()
    assert s["rebound"]["mean"] == 0.0 and s["duration"]["n"] == 0
    assert np.isnan(s["duration"]["mean"]) and s["max_displacement"]["n"] == 100
