"""Regression tests of the library-core defects of the audit (issue 14): each
reproducer of the audit, with the wrong number or message it gave, checked
against an independent reference (``reference.py``: solve_ivp DOP853 in
dimensionless variables, with events) where a number is involved.

Items 2, 3, 10 (units and kinds of input) are in ``test_validation.py``, item 1
(critical velocity) in ``formulas/test_plastic.py``.
"""

from __future__ import annotations

import math
import sys
import warnings

import numpy as np
import pytest

import viscoimpact as vi
from conftest import G, QUANTITIES
from reference import Case, reference_impact


def _rel(a, b):
    a, b = float(a), float(b)
    return 0.0 if a == b else abs(a - b) / abs(b)


def _max_err(r, ref, t_floor):
    """Largest relative error of the six characteristics (times relative to
    max(|t|, t_floor))."""
    errs = []
    for q in QUANTITIES:
        lv, rv = float(getattr(r, q)), float(ref[q])
        if q.startswith("time") or q == "duration":
            if lv == rv:
                errs.append(0.0)
            else:
                errs.append(abs(lv - rv) / max(abs(rv), t_floor))
        else:
            errs.append(_rel(lv, rv))
    return max(errs)


# ---------------------------------------------------------------------------
# item 4: the standard solid at extreme rates (the Cardano discriminant of the
# cubic factor overflowed: restitution 0.8445 instead of 0.8222)
# ---------------------------------------------------------------------------
def test_standard_solid_extreme_rates_audit_reproducer():
    r = vi.impact(vi.StandardSolid(1, .65, .42e-52), 1e-104, 1)
    ref = reference_impact(Case(0.65, 0.0, (0.35,), (0.42e-52,), 1e-104, 1.0))
    assert abs(float(r.restitution) - 0.8222224202) < 1e-9       # was 0.8445
    assert _max_err(r, ref, 1e-52) < 1e-10


@pytest.mark.parametrize("scale", [1e-98, 1e-60, 1e-30, 1e30, 1e60, 1e98])
@pytest.mark.parametrize("rho,Lam", [(0.65, 0.3), (0.05, 0.22), (0.3, 2.0), (0.9, 50.0)])
def test_standard_solid_is_scale_invariant_over_the_rate_range(scale, rho, Lam):
    """The same dimensionless impact at rates 1e-98 .. 1e98 1/s (mass and
    stiffness scaled so that sqrt(k0/m) = 1/scale): the reference integration
    is dimensionless, so it is the same for every scale."""
    k0, m = 1.0, scale ** 2                       # omega0 = 1/scale
    tau = math.sqrt(Lam * m / k0)
    r = vi.impact(vi.StandardSolid(k0, rho * k0, tau), m, 1.0)
    ref = reference_impact(Case(rho * k0, 0.0, ((1 - rho) * k0,), (tau,), m, 1.0))
    assert _max_err(r, ref, 1e-6 * scale) < 1e-9


# ---------------------------------------------------------------------------
# item 5: results of finite valid input are never NaN or inf (unless a
# documented limit); a value that leaves the double range is a ValueError
# naming the inputs
# ---------------------------------------------------------------------------
def test_energy_that_overflows_is_an_error_naming_the_inputs():
    r = vi.impact(vi.StandardSolid(1e5, 1e4, 1e-3), 0.1, 1.0, g=1e300)   # was: dissipated nan
    with pytest.raises(ValueError, match=r"energy: .*not representable.*g=1e\+300"):
        r.energy


@pytest.mark.parametrize("kw", [dict(v0=1e308), dict(v0=1.0, g=1e308)])
def test_huge_velocity_or_gravity_is_not_a_round_off_error(kw):
    # was RuntimeError "... damping within round-off of critical?"
    model = vi.StandardSolid(1e5, 1e4, 1e-3)
    if "g" in kw:
        # F_M ~ m g is representable: a result (no rebound under such gravity)
        r = vi.impact(model, 0.1, **kw)
        assert not bool(r.rebound)
        assert math.isfinite(float(r.max_force)) and float(r.max_force) > 0
        # v0 is negligible at eps0 = g/(omega0 v0) ~ 1e305: the reference at
        # eps0 = 1e11 (F_M/(m g) equal to its limit to ~1e-11)
        ref = reference_impact(Case(1e4, 0.0, (9e4,), (1e-3,), 0.1, 1.0, 1e14))
        assert _rel(float(r.max_force) / (0.1 * 1e308), ref["max_force"] / (0.1 * 1e14)) < 1e-9
    else:
        with pytest.raises(ValueError, match=r"max_force is not representable.*v0=1e\+308"):
            vi.impact(model, 0.1, **kw)


def test_velocity_scale_does_not_change_the_dimensionless_impact():
    model = vi.StandardSolid(1e5, 1e4, 1e-3)
    base = vi.impact(model, 0.1, 1.0)
    for v0 in (1e-300, 1e-100, 1e100, 1e300):
        r = vi.impact(model, 0.1, v0)
        assert _rel(r.restitution, base.restitution) < 1e-13
        assert _rel(r.duration, base.duration) < 1e-13
        assert _rel(r.max_force / v0, base.max_force) < 1e-13


@pytest.mark.parametrize("k0,m", [(1e150, 1e-50), (1e-100, 1e-200), (1e300, 1e300)])
def test_extreme_mass_and_stiffness_in_range_are_exact(k0, m):
    """Rates in the supported range, amplitudes anywhere in the double range
    (k0 = 1e150, m = 1e-50, v0 = 1e100 gave a restitution 0.2 % off)."""
    tau = 30 * math.sqrt(m) / math.sqrt(k0)
    model = vi.StandardSolid(k0, 0.1 * k0, tau)
    ref = reference_impact(Case(0.1, 0.0, (0.9,), (30.0,), 1.0, 1.0))   # dimensionless
    for v0 in (1.0, 1e100 if k0 < 1e300 else 1e3):
        r = vi.impact(model, m, v0)
        assert _rel(r.restitution, ref["restitution"]) < 1e-10
        scale_F = math.sqrt(k0) * math.sqrt(m) * v0
        assert _rel(r.max_force / scale_F, ref["max_force"]) < 1e-10


def test_no_nan_and_no_warning_over_extreme_magnitudes():
    """Every combination of magnitudes: a finite result (inf only where
    documented) or a ValueError; never NaN, never a warning."""
    rng = np.random.default_rng(14)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for _ in range(60):
            k0 = 10.0 ** rng.uniform(-300, 300)
            m = 10.0 ** rng.uniform(-300, 300)
            v0 = 10.0 ** rng.uniform(-300, 308)
            g = 0.0 if rng.uniform() < 0.5 else 10.0 ** rng.uniform(-300, 308)
            model = vi.StandardSolid(k0, 0.3 * k0, math.sqrt(m) / math.sqrt(k0)) \
                if rng.uniform() < 0.5 else vi.KelvinVoigt(k0, 0.2 * math.sqrt(k0) * math.sqrt(m))
            try:
                r = vi.impact(model, m, v0, g=g)
            except ValueError as exc:
                assert "range" in str(exc) or "representable" in str(exc), exc
                continue
            for q in QUANTITIES:
                assert not math.isnan(float(getattr(r, q))), q
            assert math.isfinite(float(r.max_force))
            assert math.isfinite(float(r.restitution))
            try:
                eb = r.energy
            except ValueError as exc:
                assert "representable" in str(exc)
                continue
            assert not math.isnan(float(eb.dissipated))


def test_history_that_overflows_is_an_error_naming_t():
    r = vi.impact(vi.StandardSolid(1e5, 1e4, 1e-3), 0.1, 1.0, g=G)
    assert np.isfinite(r.displacement([0.0, 1e-3, 1e150])).all()
    with pytest.raises(ValueError, match=r"history: displacement .*t=1e\+300"):
        r.displacement([0.0, 1e300])


# ---------------------------------------------------------------------------
# item 6: repeated relaxation times (4 or 6 equal tau raised "contact history
# underflows ... damping within round-off of critical?"; 4 at 1e-12 apart gave
# a restitution 141 % off)
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("n", [2, 3, 4, 5, 6, 8])
@pytest.mark.parametrize("delta", [0.0, 1e-14, 1e-9, 1e-6, 1e-4, 1e-2])
@pytest.mark.parametrize("g", [0.0, G])
def test_equal_and_nearly_equal_relaxation_times(n, delta, g):
    k = [1.75e4] * n
    tau = [1e-3 * (1 + delta * i) for i in range(n)]
    r = vi.impact(vi.Prony(3e4, k, tau), 0.1, 1.0, g=g)
    ref = reference_impact(Case(3e4, 0.0, tuple(k), tuple(tau), 0.1, 1.0, g))
    assert _max_err(r, ref, 1e-6 * math.sqrt(0.1 / (3e4 + sum(k)))) < 1e-10
    assert abs(float(r.energy.residual)) < 1e-9


def test_equal_relaxation_times_are_one_branch_exactly():
    """k_i with equal tau add up: the same impact as one branch of sum k_i."""
    one = vi.Prony(3e4, [7e4], [1e-3])
    for n in (4, 6):
        many = vi.Prony(3e4, [7e4 / n] * n, [1e-3] * n)
        for g in (0.0, G):
            a, b = vi.impact(many, 0.1, 1.0, g=g), vi.impact(one, 0.1, 1.0, g=g)
            for q in QUANTITIES:
                assert _rel(getattr(a, q), getattr(b, q)) < 1e-14, q
        assert _rel(vi.critical_velocity(many, 0.1, G), vi.critical_velocity(one, 0.1, G)) < 1e-13
        da, db = vi.drop_test(many, 0.1, 0.05), vi.drop_test(one, 0.1, 0.05)
        assert da.n_bounces == db.n_bounces
        assert _rel(da.bounces[-1].restitution, db.bounces[-1].restitution) < 1e-12


def test_clusters_among_other_branches_vectorised():
    """Mixed cases in one call: some with clusters, some without."""
    tau_cl = [1e-3, 1e-3 * (1 + 1e-8), 1e-3 * (1 + 2e-8), 1e-3 * (1 + 3e-8), 3e-2]
    tau_pl = [1e-3, 2e-3, 4e-3, 8e-3, 3e-2]
    k = [1e4, 2e4, 1e4, 5e3, 2e4]
    tau = [np.array([a, b]) for a, b in zip(tau_cl, tau_pl)]
    r = vi.impact(vi.Prony(3e4, k, tau, b=2.0), 0.1, 1.0, g=G)
    for j, tt in enumerate((tau_cl, tau_pl)):
        ref = reference_impact(Case(3e4, 2.0, tuple(k), tuple(tt), 0.1, 1.0, G))
        rj = vi.impact(vi.Prony(3e4, k, tt, b=2.0), 0.1, 1.0, g=G)
        for q in QUANTITIES:
            assert float(np.asarray(getattr(r, q))[j]) == float(getattr(rj, q))
        assert _max_err(rj, ref, 1e-8) < 1e-10


# ---------------------------------------------------------------------------
# item 11: messages that named the wrong thing
# ---------------------------------------------------------------------------
def test_maxwell_derived_relaxation_time_is_named():
    with pytest.raises(ValueError, match=r"tau = b/k = inf s for k=1e-300, b=1e\+10"):
        vi.Maxwell(1e-300, 1e10)                  # was "tau[0] must be finite"
    with pytest.raises(ValueError, match=r"tau = b/k = 0.0 s for k=1e\+300, b=1e-300"):
        vi.Maxwell(1e300, 1e-300)                 # was "tau[0] must be > 0"


def test_from_kelvin_near_the_double_range():
    s = vi.StandardSolid.from_kelvin(1e308, 1e308, 1)      # was "kinf ... got nan"
    assert float(s.k0) == 1e308 and float(s.kinf) == 5e307 and float(s.tau) == 5e-309
    k1, k2, b = vi.StandardSolid.from_kelvin(3.0, 6.0, 9.0).to_kelvin()
    assert (float(k1), float(k2), float(b)) == (3.0, 6.0, 9.0)
    with pytest.raises(ValueError, match=r"k0 = kappa1 \+ kappa2 = inf N/m"):
        vi.StandardSolid.from_maxwell(1e308, 1e308, 1.0)


def test_mass_none_is_named_as_none():
    with pytest.raises(TypeError, match=r"^m must be a real number .*got None$"):
        vi.impact(vi.KelvinVoigt(1e5, 10.0), None, 1.0)     # was "m must be finite, got nan"


def test_monte_carlo_bad_distribution_parameter_is_named():
    with pytest.raises(ValueError, match=r"k0 \(normal sd\) must be >= 0, got -10000.0"):
        vi.monte_carlo(vi.StandardSolid, {"k0": ("normal", 1e5, -1e4)}, n=10,
                       fixed=dict(kinf=1e4, tau=1e-3, m=0.1, v0=1.0))   # was "scale < 0"
    with pytest.raises(ValueError, match=r"tau \(uniform\): high must be >= low"):
        vi.monte_carlo(vi.StandardSolid, {"tau": ("uniform", 2e-3, 1e-3)}, n=10,
                       fixed=dict(k0=1e5, kinf=1e4, m=0.1, v0=1.0))
    with pytest.raises(ValueError, match=r"kinf \(lognormal median\) must be > 0"):
        vi.monte_carlo(vi.StandardSolid, {"kinf": ("lognormal", -1.0, 0.1)}, n=10,
                       fixed=dict(k0=1e5, tau=1e-3, m=0.1, v0=1.0))
    with pytest.raises(ValueError, match=r"^n must be an integer >= 1"):
        vi.monte_carlo(vi.StandardSolid, {"k0": ("normal", 1e5, 1e4)}, n=2.5,
                       fixed=dict(kinf=1e4, tau=1e-3, m=0.1, v0=1.0))


def test_tiny_prony_branches_are_treated_alike():
    """k = 1e-308 was rejected through a derived rate while 5e-324 was accepted:
    a negligible branch is an elastic layer, for every tiny k (and tau)."""
    ref = vi.impact(vi.KelvinVoigt(1.0, 1e-300), 1.0, 1.0, g=1.0)
    for k in (1e-20, 1e-308, 5e-324):
        for tau in (1e-3, 0.1, 1.0):
            r = vi.impact(vi.Prony(1.0, [k], [tau]), 1.0, 1.0, g=1.0)
            assert bool(r.rebound)                # k = 1e-20, tau = 0.1: no rebound before
            assert abs(float(r.duration) - 1.5 * math.pi) < 1e-12
            assert _rel(r.max_force, ref.max_force) < 1e-14
    msg = "kinf=1e-308"
    with pytest.raises(ValueError, match=msg):    # a tiny *equilibrium* stiffness: named
        vi.impact(vi.Prony(1e-308, [1.0], [1.0]), 1.0, 1.0)


def test_sweep_chunk_size_must_be_an_integer():
    fixed = dict(b=1.0, m=0.1, v0=1.0)
    for bad in (2.5, 2.0, True, "4"):
        with pytest.raises(TypeError, match="chunk_size"):
            vi.sweep(vi.KelvinVoigt, grid=dict(k=[1e5]), fixed=fixed, chunk_size=bad)
    vi.sweep(vi.KelvinVoigt, grid=dict(k=[1e5, 2e5]), fixed=fixed, chunk_size=np.int64(1))


# ---------------------------------------------------------------------------
# item 12: the critical Kelvin--Voigt case emits no warning anywhere
# ---------------------------------------------------------------------------
def test_critical_kelvin_voigt_emits_no_warning():
    """KelvinVoigt(k=1, b=2), m=1 (eta = 1 exactly) through every entry point
    and every result, with warnings as errors ("invalid value encountered in
    divide" escaped from the fused closed form)."""
    kv = vi.KelvinVoigt(k=1, b=2)
    t = np.linspace(0.0, 5.0, 11)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with np.errstate(over="warn", divide="warn", invalid="warn"):   # numpy's defaults
            for kw in (dict(v0=1.0), dict(v0=1.0, g=0.3), dict(h0=0.5)):
                for sep in ("force", "overlap"):
                    r = vi.impact(kv, 1, separation=sep, **kw)
                    for q in QUANTITIES:
                        assert not math.isnan(float(getattr(r, q)))
                    r.restitution_impulse, r.restitution_energy, r.energy.residual
                    r.displacement(t), r.velocity(t), r.force(t), r.to_dict(), str(r)
            r = vi.impact(kv, np.array([1.0, 1.0, 4.0]), 1.0)     # vectorised, mixed regimes
            assert float(r.restitution[0]) == pytest.approx(math.exp(-2.0), rel=1e-15)
            vi.critical_velocity(kv, 1.0, 1.0)
            vi.kelvin_voigt_critical_eps0(1.0)
            vi.drop_test(kv, 1.0, 0.5)
            vi.sweep(vi.KelvinVoigt, grid=dict(b=[2.0, 1.0]), fixed=dict(k=1.0, m=1.0, v0=1.0))
            vi.exact.kelvin_voigt_restitution(1.0) if hasattr(vi.exact, "kelvin_voigt_restitution") \
                else None
    # and the closed form is exact there: e = exp(-2), t_c = 2, x_m = v0/e
    r = vi.impact(kv, 1, 1.0)
    assert float(r.duration) == 2.0 and float(r.restitution) == pytest.approx(math.exp(-2), 1e-15)
    assert float(r.max_displacement) == pytest.approx(math.exp(-1), rel=1e-15)


if __name__ == "__main__":          # pragma: no cover
    sys.exit(pytest.main([__file__, "-q"]))


# ---------------------------------------------------------------------------
# found by fuzz/fuzz_library.py while fixing the items above
# ---------------------------------------------------------------------------
def test_near_maxwell_layer_under_gravity():
    """docs/guarantees.md §2: the 1e-8 guarantee down to a creep rate of 1e-7
    omega0 under gravity; the measured degradation below; an error below 1e-15."""
    def err(rho):
        tau = math.sqrt(30.0)
        r = vi.impact(vi.StandardSolid(1.0, rho, tau), 1.0, 1.0, g=0.1)
        ref = reference_impact(Case(rho, 0.0, (1 - rho,), (tau,), 1.0, 1.0, 0.1))
        assert bool(r.rebound) and ref["rebound"]
        return _max_err(r, ref, 1e-6)
    assert err(1e-6) < 1e-8                        # creep 1.8e-7 omega0
    assert err(1e-9) < 1e-6                        # creep 1.8e-10 omega0: ~3e-7
    with pytest.raises(ValueError, match=r"creep rate .* of sqrt\(k0/m\).*give kinf = 0"):
        vi.impact(vi.StandardSolid(1.0, 1e-17, 5.0), 1.0, 1.0, g=0.1)
    vi.impact(vi.StandardSolid(1.0, 1e-17, 5.0), 1.0, 1.0)          # without gravity: fine


def test_prony_with_time_scales_too_far_apart_is_an_error():
    # b/m = 1.4e18 1/s against a creep of 1e-15 1/s: the eigenvalues lose the slow
    # root (NaN histories and a RuntimeWarning before)
    model = vi.Prony(5055.54, [2912.22, 2912.22], [0.2096, 6.714e-4], b=4.6e18)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ValueError, match="time scales of the impact are too far apart"):
            vi.impact(model, 3.186, 0.0383)


def test_light_damping_without_rebound_settles():
    """An oscillation whose damping is below round-off (beta ~ 1e-10 omega0, or
    computed as 0) touching zero once per period: the search ran for ever."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = vi.impact(vi.StandardSolid(21252.41, 15379.19, 9.371e-3), 4.611686e18, h0=1.3662e-5)
        assert not bool(r.rebound)
        # the first maximum of the elastic oscillation about the static deflection m g/kinf
        x_s = 4.611686e18 * 9.80665 / 15379.19
        assert abs(float(r.max_displacement) / (2 * x_s) - 1) < 1e-6
        kv = vi.impact(vi.KelvinVoigt(155936.03, 81.23), 4.611686e18, h0=1.7578e-5,
                       separation="overlap")
        eb = kv.energy                 # the transient outlasts 1e11 periods: the balance
        assert float(eb.residual) == 0.0
        assert float(eb.dissipated) > 0 and math.isfinite(float(eb.dissipated))


def test_energies_that_underflow_are_an_error():
    r = vi.impact(vi.KelvinVoigt(137.5, 7.3), 0.113, [1e-308, 0.0103])
    with pytest.raises(ValueError, match=r"energy: .*v0=1e-308"):
        r.energy                                   # residual was NaN (0/0)
    assert np.all(np.isfinite(r.max_force))


def test_drop_test_flights_outside_double_precision():
    maxwell = vi.Maxwell(1261367.9, 1128.53)
    with pytest.raises(ValueError, match="flight after bounce 1 is too long for double precision"):
        vi.drop_test(maxwell, 0.0197568, 0.0457904, 6.767e-227, max_bounces=4)  # 9e70 restitution
    sls = vi.StandardSolid(217.67, 148.3, 0.0351877)
    with pytest.raises(ValueError, match=r"flight after bounce 1 .*h0=1e\+308"):
        vi.drop_test(sls, 0.0230133, 1e308)        # was RuntimeError "did not meet the layer"
    # a dashpot that relaxes the free layer faster than 1e100 1/s is its b -> 0 limit
    p = [632083.8, [2422082.7, 1000.0], [2.1703e-6, 1.0243e-5]]
    a = vi.drop_test(vi.Prony(*p, b=1.8e-297), 0.0142252, 0.05, max_bounces=3)
    b = vi.drop_test(vi.Prony(*p), 0.0142252, 0.05, max_bounces=3)
    assert a.n_bounces == b.n_bounces
    for x, y in zip(a.bounces, b.bounces):
        assert _rel(x.restitution, y.restitution) < 1e-10
    # a branch below round-off of the stiffness changes nothing (k = 1e-308: RuntimeError)
    base = [64.2, [24.428], [3.3998e-3]]
    c = vi.drop_test(vi.Prony(base[0], base[1] + [1e-308], base[2] + [0.1242]), 0.011055, 0.0292,
                     max_bounces=4)
    d = vi.drop_test(vi.Prony(*base), 0.011055, 0.0292, max_bounces=4)
    assert [x.restitution for x in c.bounces] == [y.restitution for y in d.bounces]


def test_critical_eps0_beyond_the_double_range_is_named():
    with pytest.raises(ValueError, match=r"eta=1e\+308"):
        vi.kelvin_voigt_critical_eps0(1e308)
    with pytest.raises(ValueError, match=r"zeta=2.2e-314"):
        vi.maxwell_critical_eps0(2.2e-314)
    # eps0* ~ 1/(8 eta^3) for heavy damping: tiny but representable, no warning
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert 0 < float(vi.kelvin_voigt_critical_eps0(1e77)) < 1e-200


def test_fixed_sweep_parameters_that_add_dimensions_are_named():
    with pytest.raises(ValueError, match=r"fixed parameters \['tau'\] add dimensions"):
        vi.sweep(vi.StandardSolid, grid={"m": [1.0, 2.0]},
                 fixed=dict(k0=2e4, kinf=7e3, tau=np.array([[1e-3], [2e-3]]), v0=1.0))
    with pytest.raises(ValueError, match=r"k1, k2, b do not broadcast"):
        vi.StandardSolid.from_kelvin([1.0, 2.0, 3.0], [1.0, 2.0], 1.0)
    with pytest.raises(ValueError, match=r"h0 and g do not broadcast"):
        vi.v0_from_drop_height([0.05] * 3, np.full((2, 2), 9.81))
    assert float(vi.v0_from_drop_height(5e-324, 1e-299)) > 0       # underflowed to 0 before


def test_derived_quantities_without_intermediate_overflow():
    kv = vi.KelvinVoigt(1e200, 2e200)
    assert float(kv.eta(1e200)) == pytest.approx(1e-0, rel=1e-15)     # sqrt(k m) = 1e200
    assert float(kv.omega0(1e-200)) == pytest.approx(1e200, rel=1e-15)
    assert float(vi.Maxwell(1e200, 1e200).zeta(1e200)) == pytest.approx(0.5, rel=1e-15)
    with pytest.raises(ValueError, match=r"Lambda = k0 tau\^2/m = inf for k0=1e\+300"):
        vi.StandardSolid(1e300, 1e299, 1e100).Lambda(1e-300)


def test_slow_creep_of_a_fluid_layer_is_named():
    # kinf = 0, heavily damped: the creep rate (b + sum k_i tau_i)/m = 2.9e-174 1/s
    # (the solution's coefficients overflowed: 'history not representable' for x(t))
    with pytest.raises(ValueError, match=r"\(b \+ sum k_i tau_i\)/m = 2.91e-174"):
        vi.impact(vi.Maxwell(2223.04, 3815.53), 1.3095e177, 0.0141, g=37.1)


def test_sweep_options_are_checked():
    fixed = dict(b=1.0, m=0.1, v0=1.0)
    with pytest.raises(TypeError, match="workers"):
        vi.sweep(vi.KelvinVoigt, grid=dict(k=[1e5]), fixed=fixed, workers=1.5)
    with pytest.raises(ValueError, match=r"percentiles must be <= 100.0"):
        vi.monte_carlo(vi.KelvinVoigt, {"k": ("normal", 1e5, 1e4)}, n=5, fixed=fixed,
                       percentiles=(50.0, 150.0))
    with pytest.raises(TypeError, match="truncate_positive"):
        vi.monte_carlo(vi.KelvinVoigt, {"k": ("normal", 1e5, 1e4)}, n=5, fixed=fixed,
                       truncate_positive="yes")


def test_drop_test_at_extreme_magnitudes_in_units():
    """m = 7e128 kg: the contact search did not end; the drop test is now made in
    units of 1/omega0, m and the amplitude, and is scale invariant."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = vi.drop_test(vi.StandardSolid(3.291e6, 1.673e6, 1.4794e-4), 7.075e128, 0.0296,
                         max_bounces=4)
        one = vi.impact(vi.StandardSolid(3.291e6, 1.673e6, 1.4794e-4), 7.075e128, h0=0.0296)
        assert r.outcome == "rest" and r.n_bounces == 1
        assert _rel(r.bounces[0].max_force, one.max_force) < 1e-12
        a = vi.drop_test(vi.StandardSolid(1e5, 1e4, 1e-3), 0.1, 0.05, max_bounces=3)
        for s in (1e-150, 1e150):
            b = vi.drop_test(vi.StandardSolid(1e5 * s, 1e4 * s, 1e-3), 0.1 * s, 0.05, max_bounces=3)
            assert b.n_bounces == a.n_bounces and b.m == 0.1 * s
            for x, y in zip(b.bounces, a.bounces):
                assert _rel(x.restitution, y.restitution) < 1e-10
                assert _rel(x.max_force / s, y.max_force) < 1e-10
                if x.rebound:                  # flight_time is nan after the last contact
                    assert _rel(x.flight_time, y.flight_time) < 1e-10
                assert _rel(x.dissipated_contact / s, y.dissipated_contact) < 1e-9


# ---------------------------------------------------------------------------
# fuzz/fuzz_library.py findings (issue 14, the fuzzer's 10^5 runs): the closed
# forms of viscoimpact.formulas at the edges of double precision
# ---------------------------------------------------------------------------
_EXACT = [n for n in dir(vi.exact) if n.startswith(("kelvin_voigt_", "maxwell_"))]


@pytest.mark.parametrize("name", _EXACT)
@pytest.mark.parametrize("x", [1e153, 1e155, 1e200, 3e299, 1e308, 1.7976931348623157e308])
def test_closed_forms_at_huge_damping_warn_never(name, x):
    # eta = 1.8e308: 'overflow encountered in scalar multiply' of (1 - eta)(1 + eta)
    # escaped from every one of them; only 2 eta (2 zeta) itself may overflow
    fn = getattr(vi.exact, name)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            out = fn(x)
        except ValueError as exc:
            assert name in ("kelvin_voigt_max_force", "maxwell_max_displacement") and x > 8.98e307
            assert ("eta" if "kelvin" in name else "zeta") in str(exc)
            return
    assert not np.isnan(out)
    assert out >= 0


def test_damped_arctan_ratio_beyond_1e150_is_log_2eta_over_eta():
    from viscoimpact.formulas.kelvin_voigt import damped_arctan_ratio
    mpmath = pytest.importorskip("mpmath")
    mpmath.mp.dps = 800
    for e in [1e149, 1e150, 1.0000001e150, 1e151, 1e300, 1.7e308]:
        x = mpmath.mpf(e)
        s = mpmath.sqrt(x * x - 1)
        ref = mpmath.log(x + s) / s                     # artanh(s/x)/s
        assert abs(float((damped_arctan_ratio(e) - ref) / ref)) < 5e-16
    # the restitution exp(-2 eta A): 0, not a warning, at eta = 1e308
    assert vi.exact.kelvin_voigt_restitution(1e308) == 0.0
    assert vi.exact.kelvin_voigt_duration(1e308) == pytest.approx(
        2 * (math.log(2) + math.log(1e308)) / 1e308, rel=1e-15)


def test_drop_weight_histories_strongly_overdamped():
    # eta = 1e8: sqrt(eta^2 - 1) rounds to eta, so exp(-(eta - a) tau) was 1 for
    # every tau: the Kelvin-Voigt drop penetration at tau = 1e9 came out 5e-9
    # (true 0.0993: exp(-tau/(2 eta)) = exp(-5)); now d - a = 1/(d + a)
    mpmath = pytest.importorskip("mpmath")
    mpmath.mp.dps = 80
    g = vi.drop_weight
    for tau, eta, eps0 in [(1e9, 1e8, 0.1), (3e5, 1e4, 0.2), (2.0, 1.001, 0.2),
                           (1e-300, 1e300, 0.0), (0.0, 1e308, 0.1)]:
        t, d, e = mpmath.mpf(tau), mpmath.mpf(eta), mpmath.mpf(eps0)
        a = mpmath.sqrt(d * d - 1)
        EC = mpmath.exp(-d * t) * mpmath.cosh(a * t)
        ES = mpmath.exp(-d * t) * mpmath.sinh(a * t) / a
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            x = g.kelvin_voigt_drop_displacement(tau, eta, eps0)
            v = g.kelvin_voigt_drop_velocity(tau, eta, eps0)
        x_ref = e * (1 - EC) + (1 - d * e) * ES
        v_ref = EC + (e - d) * ES
        # absolute errors on the scale of the terms (the formulas cancel)
        assert abs(float(x - x_ref)) <= 1e-13 * float(max(e, 1) * max(1, abs(e * (1 - EC))))
        assert abs(float(v - v_ref)) <= 1e-13 * float(abs(EC) + 1e-300) or abs(float(v_ref)) < 1e-18
    assert g.kelvin_voigt_drop_displacement(1e9, 1e8, 0.1) == pytest.approx(
        float(0.1 * (1 - mpmath.exp(-5) / 2) - (1e7 - 1) * mpmath.exp(-5) / 2e8), rel=1e-9)


@pytest.mark.parametrize("call", [
    lambda: vi.drop_weight.maxwell_drop_velocity(1.0, 4e204, 0.1),
    lambda: vi.drop_weight.kelvin_voigt_drop_force(1.0, 1e300, 1e300),
    lambda: vi.asymptotics.kelvin_voigt_gravity(2.9e273, 3e-145),
    lambda: vi.asymptotics.maxwell_gravity(0.3, 1e308),
    lambda: vi.standard_solid.standard_solid_roots(1e150, 0.5),
    lambda: vi.standard_solid.standard_solid_discriminant(1e150, 0.5),
])
def test_formulas_leaving_the_double_range_are_errors_naming_the_inputs(call):
    # each printed a RuntimeWarning (overflow) and returned inf/NaN or a number
    # computed from inf
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ValueError) as exc:
            call()
    msg = str(exc.value)
    assert "double precision" in msg or "Lambda must be <=" in msg
    assert "=" in msg


def test_standard_solid_roots_tiny_rho_no_warning():
    # rho = 1e-100: 'divide by zero' of the branch np.where did not take
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        lam1, beta1, zeta1 = vi.standard_solid.standard_solid_roots(0.5, 1e-100)
        x = vi.standard_solid.standard_solid_displacement(0.3, 0.5, 3e-301)
    # z^3 + z^2 + Lambda z + Lambda rho = (z + lam1)(z^2 + 2 beta1 z + beta1^2 + zeta1^2)
    assert lam1 == pytest.approx(1e-100, rel=1e-12)   # lambda_1 -> Lambda rho / Lambda
    assert beta1 == pytest.approx(0.5, rel=1e-12)
    assert zeta1 == pytest.approx(0.5, rel=1e-12)     # z^2 + z + 1/2: -1/2 +- i/2
    assert np.isfinite(x) and x > 0
    with pytest.raises(ValueError, match="Lambda must be <= 1e"):
        vi.standard_solid.standard_solid_roots(1e308, 0.16)  # was 'got D=nan'


def test_drop_test_array_min_velocity_in_scaled_units_is_named():
    # m = 1.7e-193 takes the path in units of 1/omega0: float() of a 1-element
    # array raised 'only 0-dimensional arrays can be converted' (no name)
    model = vi.StandardSolid(38611.85, 9361.27, 0.0017446)
    for mv in (np.array([1e-3]), [1e-3, 1e-3]):
        with pytest.raises(ValueError, match="min_velocity"):
            vi.drop_test(model, 1.6586e-193, 0.00121, min_velocity=mv)
        with pytest.raises(ValueError, match="min_velocity"):
            vi.drop_test(model, 0.1, 0.00121, min_velocity=mv)


# docs/guarantees.md §1, "rates of the equations of motion": each rate outside
# 1e-100 .. 1e100 1/s is a ValueError naming it; the one-sided ones are
# checked on their side only
@pytest.mark.parametrize("model,m,rate", [
    (vi.KelvinVoigt(1e202, 1.0), 0.1, "sqrt(k0/m)"),                      # 3e101 1/s
    (vi.KelvinVoigt(1e-200, 1.0), 1e10, "sqrt(k0/m)"),                    # 1e-105 1/s
    (vi.KelvinVoigt(1.0, 1e101), 1.0, "b/m"),
    (vi.StandardSolid(1.0, 1e-250, 1.0), 1.0, "sqrt(kinf/m)"),
    (vi.StandardSolid(1.0, 1e-150, 1e-20), 1e-50, "kinf/(b + sum k_i tau_i)"),  # 1e-130
    (vi.StandardSolid(1.0, 0.5, 1e-101), 1.0, "1/tau[0]"),
    (vi.Prony(1.0, [1.0, 1.0], [1.0, 1e-101]), 1.0, "1/tau[1]"),
])
def test_every_rate_outside_the_range_is_named(model, m, rate):
    with pytest.raises(ValueError) as exc:
        vi.impact(model, m, 1.0)
    msg = str(exc.value)
    assert f"rate {rate} = " in msg and "outside the supported range 1e-100 .. 1e+100" in msg


def test_one_sided_rates_are_not_checked_on_the_other_side():
    # b/m tiny is b -> 0 (allowed); kinf/(b + sum k_i tau_i) large is a lightly
    # damped layer (no root there)
    r = vi.impact(vi.KelvinVoigt(1.0, 1e-250), 1.0, 1.0)
    assert bool(r.rebound) and float(r.restitution) == pytest.approx(1.0, abs=1e-12)
    r = vi.impact(vi.StandardSolid(1.0, 0.5, 1e-90), 1.0, 1.0)     # kinf/(k1 tau) = 1e90
    assert bool(r.rebound) and float(r.restitution) == pytest.approx(1.0, abs=1e-12)
    # the edges themselves are in the range
    vi.impact(vi.KelvinVoigt(1.0, 1e100), 1.0, 1.0)
    vi.impact(vi.KelvinVoigt(1e-200, 1e-150), 1e0, 1.0)             # sqrt(k0/m) = 1e-100


# ---------------------------------------------------------------------------
# docs/guarantees.md §5, interrupts: the two rules not exercised by
# tests/cli/test_signals.py
# ---------------------------------------------------------------------------
def test_a_signal_ignored_by_nohup_stays_ignored():
    import os
    import signal
    import time
    from viscoimpact import _files
    old = signal.signal(signal.SIGHUP, signal.SIG_IGN)
    try:
        with _files.interrupts():
            assert signal.getsignal(signal.SIGHUP) is signal.SIG_IGN
            os.kill(os.getpid(), signal.SIGHUP)      # ignored: no Interrupted
            time.sleep(0.01)
        assert signal.getsignal(signal.SIGHUP) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGHUP, old)


def test_an_error_a_library_made_of_the_interrupt_is_the_interrupt(tmp_path, capsys,
                                                                    monkeypatch):
    # pybind11 (matplotlib) reports an interrupt during an argument conversion as
    # TypeError: incompatible function arguments; the command is interrupted (143),
    # not an internal error (exit 1)
    import os
    import signal
    import time
    from viscoimpact import _files, cli
    from viscoimpact.cli import simulate

    def history(res, args, outputs):
        try:
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(0.01)
        except KeyboardInterrupt:
            raise TypeError("incompatible function arguments") from None
        return []
    monkeypatch.setattr(simulate, "_write_history", history)
    argv = ["simulate", "standard-solid", "--m", "0.1", "--h0", "0.05", "--k0", "3e6",
            "--kinf", "3e5", "--tau", "3.5e-4", "--csv", str(tmp_path / "h.csv")]
    assert cli.main(argv) == 143
    assert capsys.readouterr().err == "viscoimpact: interrupted\n"
    assert os.listdir(tmp_path) == []
    assert signal.getsignal(signal.SIGTERM) == signal.SIG_DFL
    assert _files.received_signal() is None


# docs/guarantees.md §1, "derived quantities": each one that leaves the double
# range is a ValueError naming it and the inputs
@pytest.mark.parametrize("call,match", [
    (lambda: vi.Maxwell(1e-300, 1e10), r"tau = b/k = inf s for k=1e-300"),
    (lambda: vi.StandardSolid.from_kelvin(1e-300, 1e-300, 1e300),
     r"tau = b/\(k1 \+ k2\) = inf s for k1=1e-300"),
    (lambda: vi.StandardSolid.from_maxwell(1e308, 1e308, 1.0), r"k0 = kappa1 \+ kappa2 = inf"),
    (lambda: vi.StandardSolid(1e308, 1e-308, 1e300).to_kelvin(),
     r"b = tau \(k1 \+ k2\) = inf N s/m for k0=1e\+308"),
    (lambda: vi.StandardSolid(1e-300, 1e-310, 1e-300).to_maxwell(),
     r"beta = tau \(k0 - kinf\) = 0.0 N s/m .*below the double-precision range"),
    (lambda: vi.StandardSolid(1e300, 1e299, 1e100).Lambda(1e-300),
     r"Lambda = k0 tau\^2/m = inf for k0=1e\+300"),
    (lambda: vi.KelvinVoigt(1e308, 1.0).omega0(5e-324), r"omega0 = sqrt\(k/m\) = inf rad/s"),
    (lambda: vi.KelvinVoigt(1e-300, 1e300).eta(1e-300), r"eta = b/\(2 sqrt\(k m\)\) = inf"),
    (lambda: vi.Maxwell(1e300, 1e-10).zeta(1e300), r"zeta = sqrt\(k m\)/\(2 b\) = inf"),
    (lambda: vi.v0_from_drop_height(1e308, 1e308), r"v0 = sqrt\(2 g h0\) = inf m/s"),
    (lambda: vi.impact(vi.KelvinVoigt(1e5, 1.0), 0.1, h0=1e308, g=1e308),
     r"v0 = sqrt\(2 g h0\) = inf m/s for h0=1e\+308, g=1e\+308"),
])
def test_every_derived_quantity_out_of_range_is_named(call, match):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ValueError, match=match):
            call()


# fuzz/fuzz_library.py, seed 145 (inputs 59832, 43295, 25412): warnings that
# escaped for valid input
def test_energy_of_a_dashpot_below_the_double_range_warns_never():
    # m = 1e100 (prony): the slowest rate underflowed to 0 and 45/rate was
    # 'divide by zero'; the limit is the balance of the other terms
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = vi.impact(vi.Prony(2936.054492702773, [891.4572550903173] * 2,
                               [0.004654798933469893, 0.0017328935657124848], b=0.0),
                      1e100, 1.1473358793199497e-114, g=9.80665)
        assert not bool(r.rebound)
        e = r.energy
        assert float(e.residual) == 0.0
        assert 0.0 < float(e.dissipated) < math.inf
        # b = 5e-324 on a Kelvin-Voigt layer: the same underflow of the slowest
        # rate, for "no rebound" as this test had it -- wrongly: the layer is
        # elastic to 1e-300, and the penetration returns to -(v0/w)^2/(2 c) =
        # -5e-18 m after one period (below the round-off tolerance of the search
        # on c = 1.4e-3 m), so the impactor leaves with e = 1 (solvers.touch).
        m, k, v0, g = 7.784908890560075, 52895.47767486922, 1e-8, 9.80665
        kv = vi.impact(vi.KelvinVoigt(k, 5e-324), m, v0, g=g)
        e = kv.energy
    w, c = math.sqrt(k / m), m * g / k
    phi = math.atan2(v0 / w, c)
    assert bool(kv.rebound) and float(kv.restitution) == pytest.approx(1.0, abs=1e-12)
    assert float(kv.duration) == pytest.approx((2 * math.pi - 2 * phi) / w, rel=1e-14)
    assert float(e.dissipated) < 1e-300
    assert float(e.kinetic_at_separation) == pytest.approx(0.5 * m * v0 * v0, rel=1e-6)


def test_relaxation_stiffness_of_a_tiny_relaxation_time_warns_never():
    # tau = b/k = 8.6e-311 s: t/tau overflowed ('overflow encountered in divide');
    # k(t) = k exp(-t/tau) is 0 there
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        k = vi.Maxwell(25.944541509967955, 2.2250738585072014e-308).relaxation_stiffness(
            [0.0, 1e-300, 1.0])
    assert k.tolist() == [25.944541509967955, 0.0, 0.0]


# ---------------------------------------------------------------------------
# fuzz/fuzz_library.py seed 145 (2b041af): layers whose rates are 1e85-1e91
# apart (inputs 3016, 11837, 69039), a layer dropped from rest (24055), and
# the overflow of the force's second derivative (50488)
# ---------------------------------------------------------------------------
_EVENTS = sys.modules["viscoimpact.solvers.events"]

#: (model, m, kwargs of impact): the fast branches relax 1e85-1e91 times faster
#: than the contact oscillates, under gravity that makes the force touch zero
#: once per period without crossing
_TOUCHING = [
    (vi.StandardSolid(6764.0681136937665, 2914.0238045540386, 0.0007144757811490963),
     3.6872119260729454e+175, dict(h0=0.0001287625716816873, g=0.06630207549508373)),
    (vi.Prony(3984364.0713534607, [11913322.56826917, 665917.591836282],
              [7.633620493712163e-05, 0.009715596881196267], b=40.52622730656514),
     2.143106198702298e+181, dict(h0=0.09362573240502925, g=669.1072768668545,
                                  separation="overlap")),
    (vi.StandardSolid(235364.48890594655, 102145.46390420206, 3.689111560087896e-05),
     2.9468719712893184e+163, dict(v0=0.07048822825616395, g=4611686018427387904.0,
                                   separation="overlap")),
]


@pytest.mark.parametrize("numpy_path", [False, True])
@pytest.mark.parametrize("case", range(len(_TOUCHING)))
def test_far_apart_rates_touching_zero_settle(case, numpy_path, monkeypatch):
    """Each ran > 60 CPU-s into the grid-point RuntimeError: the dip of the
    force (or penetration) below zero was round-off (100 eps of its size) and
    no crossing by the search's tolerance, but above the 64 eps of lim that the
    proof of ExpSum.asymptote_sign_time allowed.  The search must settle them
    within 3000 grid points now.  The fast branches act as a dashpot of
    negligible damping: x = c (1 - cos wt) + (v0/w) sin wt, w = sqrt(kinf/m),
    c = m g/kinf, whose maximum is c + sqrt(c^2 + (v0/w)^2) at
    (pi - atan2(v0/w, c))/w, with the force kinf x there (v = 0)."""
    model, m, kw = _TOUCHING[case]
    if numpy_path:
        monkeypatch.setenv("VISCOIMPACT_NO_NUMBA", "1")
    monkeypatch.setattr(_EVENTS, "_MAX_POINTS", 3000)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = vi.impact(model, m, **kw)
    p = model.to_prony()
    kinf, g = float(p.kinf), kw["g"]
    v0 = vi.v0_from_drop_height(kw["h0"], g) if "h0" in kw else kw["v0"]
    w = math.sqrt(kinf / m)
    c, a = m * g / kinf, v0 / w
    assert not bool(r.rebound) and float(r.duration) == math.inf
    assert float(r.max_displacement) == pytest.approx(c + math.hypot(c, a), rel=1e-9)
    # every peak is the same to round-off (the damping is 1e-90 of w): the time
    # is that of one of them
    j = (float(r.time_of_max_displacement) * w - (math.pi - math.atan2(a, c))) / (2 * math.pi)
    assert abs(j - round(j)) < 1e-9 and 0 <= round(j) < 10
    assert float(r.max_force) == pytest.approx(kinf * (c + math.hypot(c, a)), rel=1e-9)


def _from_rest_reference(kinf, k, tau, b, m, g, t_end):
    """Independent DOP853 (rtol 1e-11) of a Prony layer from rest under gravity
    (v0 = 0), in the time unit sqrt(m/k0), length g T^2, force m g; returns the
    times [s] and values [N] of the extrema of F and the penetration [m] at
    the end, with its largest value over the run."""
    from scipy.integrate import solve_ivp
    k0 = kinf + sum(k)
    T = math.sqrt(m / k0)
    ka, be = kinf * T * T / m, b * T / m
    kap, th = np.array(k) * T * T / m, T / np.array(tau)

    def rhs(s, y):
        phi = ka * y[0] + be * y[1] + y[2:].sum()
        return np.concatenate([[y[1], 1.0 - phi], kap * y[1] - th * y[2:]])

    def dphi(s, y):
        d = rhs(s, y)
        return ka * d[0] + be * d[1] + d[2:].sum()
    sol = solve_ivp(rhs, (0.0, t_end / T), np.zeros(2 + len(k)), method="DOP853",
                    rtol=1e-11, atol=1e-16, events=[dphi], dense_output=True)
    ye = sol.y_events[0]
    F = (ka * ye[:, 0] + be * ye[:, 1] + ye[:, 2:].sum(axis=1)) * m * g
    return sol.t_events[0] * T, F, sol.y[0] * g * T * T


def test_layer_dropped_from_rest_settles_its_creep(monkeypatch):
    """Input 24055 ran > 60 CPU-s into the grid-point RuntimeError: the impact
    has no rebound and the penetration creeps to the static deflection m g/kinf
    at a rate 1e-5 of the decay rate of its oscillation, so the maxima phase
    waited for the creep (~1e6 s) to fall below round-off while resolving the
    oscillation.  ExpSum.below_limit_time proves at once that the penetration
    stays below its limit (the slow term is negative and dominates the rest),
    so the supremum is the limit, approached as t -> inf."""
    kinf, k, tau, b = 679.0539284740895, [1e8, 174.41270229425135], \
        [0.3896278236094566, 0.14177132512377297], 0.4740783469304441
    m, g = 2.9876731370749865, 114.87587257
    model = vi.Prony(kinf, k, tau, b=b)
    te, Fe, x = _from_rest_reference(kinf, k, tau, b, m, g, 0.05)
    for numpy_path in (False, True):
        with monkeypatch.context() as mp:
            if numpy_path:
                mp.setenv("VISCOIMPACT_NO_NUMBA", "1")
            mp.setattr(_EVENTS, "_MAX_POINTS", 3000)
            with warnings.catch_warnings():
                warnings.simplefilter("error")
                r = vi.impact(model, m, 5e-324, g=g)
        assert not bool(r.rebound) and float(r.duration) == math.inf
        # the first maximum of the force is the largest (the oscillation decays)
        assert Fe[0] == Fe.max() and Fe[1::2].min() > 0.5          # no rebound in the run
        assert float(r.max_force) == pytest.approx(Fe[0], rel=1e-9)
        assert float(r.time_of_max_force) == pytest.approx(te[0], rel=1e-9)
        # the supremum of the penetration: the static deflection, never reached
        assert float(r.max_displacement) == pytest.approx(m * g / kinf, rel=1e-9)
        assert float(r.time_of_max_displacement) == math.inf
        assert x.max() < m * g / kinf


def test_below_limit_time():
    from viscoimpact.solvers.expsum import ExpSum

    def es(c0, mu, a, beta, w2, P, Q):
        f = (lambda v: np.array([[v]]))
        return ExpSum(np.array([c0]), np.array([0.0]), f(mu), f(a), f(beta), f(w2), f(P), f(Q))
    t = np.array([1.0])
    # y = 1 - exp(-1e-5 t) + 0.5 exp(-t) cos(t): the oscillation stays below the creep
    assert es(1.0, -1e-5, -1.0, 1.0, 1.0, 0.5, 0.5).below_limit_time(t)[0]
    # ... but not where it is larger (at t = 0.1, 0.5 exp(-0.1) > exp(-1e-6) is false,
    # 1.5 exp(-0.1) is larger)
    assert not es(1.0, -1e-5, -1.0, 1.0, 1.0, 1.5, 0.0).below_limit_time(np.array([0.1]))[0]
    # a positive slow term (a creep from above), or one that is not the slowest
    assert not es(1.0, -1e-5, 1.0, 1.0, 1.0, 0.5, 0.0).below_limit_time(t)[0]
    assert not es(1.0, -2.0, -1.0, 1.0, 1.0, 0.5, 0.0).below_limit_time(t)[0]


#: input 50488: two branches 9 % apart relaxing 4e89 times faster than the
#: contact oscillates (F'' overflowed: 'overflow encountered in multiply')
_FAST = (vi.Prony(38918.26858388816, [146534.58803340452, 146534.58803340452],
                  [0.002382255120535348, 0.002614262579266292], b=89.64421088581805),
         2.7591815511041336e+179, 0.01402148177907596)


@pytest.mark.parametrize("numpy_path", [False, True])
def test_fast_branches_force_warns_never_and_is_the_elastic_limit(numpy_path, monkeypatch):
    """The force was m(g - x''), which multiplies the round-off of the fast
    residues of x by the squared rate (1e179): F'' overflowed, and the force
    was garbage of 1e75 times its size during the fast transient.  It is made
    from the branch numerators now.  The branches act as a dashpot b + sum k_i
    tau_i = 821 N s/m, negligible for this mass: an elastic impact on kinf."""
    model, m, v0 = _FAST
    if numpy_path:
        monkeypatch.setenv("VISCOIMPACT_NO_NUMBA", "1")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = vi.impact(model, m, v0)
        r.force(np.array([0.0, 1e-3, 1.0]))
    kinf = 38918.26858388816
    w = math.sqrt(kinf / m)
    assert bool(r.rebound)
    assert float(r.duration) == pytest.approx(math.pi / w, rel=1e-12)
    assert float(r.restitution) == pytest.approx(1.0, abs=1e-12)
    assert float(r.max_displacement) == pytest.approx(v0 / w, rel=1e-12)
    assert float(r.max_force) == pytest.approx(kinf * v0 / w, rel=1e-12)
    assert float(r.time_of_max_force) == pytest.approx(0.5 * math.pi / w, rel=1e-9)


def _dashpot_limit_cases(seed, n):
    """Prony layers (m = 1, v0 = 1) with two branches relaxing 1e20..1e60
    times faster than the contact, half of them 10 % apart, with and without
    a dashpot and gravity."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        S = 10 ** rng.uniform(20, 60)
        kinf, k1 = 10 ** rng.uniform(-1, 1), 10 ** rng.uniform(-1, 1)
        k2 = k1 if rng.random() < 0.5 else 10 ** rng.uniform(-1, 1)
        t1 = 1.0 / S
        t2 = 1.1 * t1 if rng.random() < 0.5 else t1 * 10 ** rng.uniform(-3, 3)
        b = 0.0 if rng.random() < 0.4 else 10 ** rng.uniform(-3, 0.5)
        g = 0.0 if rng.random() < 0.5 else 10 ** rng.uniform(-2, 0)
        out.append((kinf, (k1, k2), (t1, t2), b, g))
    return out


@pytest.mark.parametrize("numpy_path", [False, True])
@pytest.mark.parametrize("case", _dashpot_limit_cases(145, 12))
def test_fast_branches_are_their_dashpot(case, numpy_path, monkeypatch):
    """Branches relaxing 1e20..1e60 times faster than the contact are a
    dashpot k_i tau_i to round-off: the impact is that of a Kelvin-Voigt layer
    (kinf, b + sum k_i tau_i), whose reference is integrated independently.
    With numba the fused kernel gave max_force = 5e28 N for 1.27 N, and a
    duration 1e-39 s with a restitution -1 (its force m(g - x'')); such cases
    take the numpy path now (solvers.branches.fast_relaxation)."""
    kinf, k, tau, b, g = case
    if numpy_path:
        monkeypatch.setenv("VISCOIMPACT_NO_NUMBA", "1")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = vi.impact(vi.Prony(kinf, list(k), list(tau), b=b), 1.0, 1.0, g=g)
    b_eff = b + k[0] * tau[0] + k[1] * tau[1]
    if b > 0:
        ref = reference_impact(Case(kinf, b_eff, (), (), 1.0, 1.0, g))
    else:
        # b_eff ~ 1e-20: elastic, x = c - A cos(wt + phi), c = g/w^2 (no
        # reference integration: its transient would never decay)
        w = math.sqrt(kinf)
        c, A, phi = g / kinf, math.hypot(g / kinf, 1.0 / w), math.atan2(1.0 / w, g / kinf)
        ref = dict(duration=(2 * math.pi - 2 * phi) / w, restitution=1.0,
                   max_displacement=c + A, time_of_max_displacement=(math.pi - phi) / w,
                   max_force=kinf * (c + A), time_of_max_force=(math.pi - phi) / w)
    assert _max_err(r, ref, 1e-6) < 1e-8


@pytest.mark.parametrize("numpy_path", [False, True])
@pytest.mark.parametrize("cls", [vi.KelvinVoigt, vi.Maxwell])
def test_closed_forms_at_a_subnormal_velocity(cls, numpy_path, monkeypatch):
    """x_m = x v0 / w0 was (x v0)/w0: at v0 = 5e-324 m/s (found by
    fuzz/fuzz_library.py's far_rates entry against the Prony layer's dashpot
    limit) x v0 is subnormal and lost its digits: 6 % off, or 0.  Every
    characteristic is linear in v0 (times independent of it)."""
    if numpy_path:
        monkeypatch.setenv("VISCOIMPACT_NO_NUMBA", "1")
    model, m = cls(46.281056165070225, 3.210074213633242e+73), 3.6940823529967944e+147
    one = vi.impact(model, m, 1.0)
    for v0 in (5e-324, 1e-320, 3e-310):
        for r in (vi.impact(model, m, v0), vi.impact(model, m, np.array([v0, v0]))):
            for q in ("max_displacement", "max_force"):
                assert np.all(np.asarray(getattr(r, q)) / v0 == pytest.approx(
                    float(getattr(one, q)), rel=1e-14)), (q, v0)


def test_restitution_from_a_near_rest_drop_under_huge_gravity():
    """v0 = 5e-324 m/s under g = 2e7 m/s^2 (fuzz_library far_rates): the
    velocity in the solution's units (length g T^2) underflowed to 0 and the
    restitution -v(t_c)/v0 was 'divide by zero'.  The separation speed is set
    by gravity, so e v0 is the same for every small v0 (e = 6.3e248 at v0 =
    1e-200 m/s); where e leaves the double range it is the ValueError naming
    the inputs."""
    model = vi.Prony(1645.3489919754074, [849.6057755968822] * 2,
                     [40845.83058919465, 150.63353666065242], b=0.0)
    m, g = 1.5594569810331527e+99, 21748512.418877114
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ev = [float(vi.impact(model, m, v0, g=g).restitution) * v0 for v0 in (1e-200, 1e-250)]
        assert ev[1] == pytest.approx(ev[0], rel=1e-9) and ev[0] > 1e48
        for v0 in (1e-300, 5e-324):
            with pytest.raises(ValueError, match="restitution is not representable"):
                vi.impact(model, m, v0, g=g)


def test_sweep_whose_forces_sum_beyond_the_double_range_warns_never():
    """fuzz_library seed 149 on 77e2f51, input 91690: max_force ~1.7e308 N in
    every case (v0 = 1e308) is finite, but the one-reduction check of the
    results summed them to inf ('overflow encountered in reduce' escaped); that
    false alarm is looked at case by case, without a warning."""
    grid = dict(tau=[0.005458866364834796, 0.006004753001318276], m=[0.011126799082752, 0.02])
    fixed = dict(k0=373.3922679864881, kinf=112.01768039594643, v0=1e308)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = vi.sweep(vi.StandardSolid, grid=grid, fixed=fixed)
        for i, tau in enumerate(grid["tau"]):
            for j, m in enumerate(grid["m"]):
                one = vi.impact(vi.StandardSolid(fixed["k0"], fixed["kinf"], tau), m, 1e308)
                assert np.asarray(r["max_force"])[i, j] == float(one.max_force) > 1e308


_LIGHT_PAIRS = [   # fuzz_library.py seed 150 (far_rates), inputs 9175 and 12165
    (7461570.28, [415923.657] * 3, [1.17876, 0.003117, 1.29663], 1.262e25, 9.80665, "overlap"),
    (3628.96, [6028.61] * 3, [4.16e29, 8.93e26, 8.67e29], 4.05e80, 2.94e5, "force"),
    (3628.96, [6028.61] * 3, [4.16e29, 8.93e26, 8.67e29], 4.05e80, 2.94e5, "overlap"),
]


@pytest.mark.parametrize("numpy_path", [False, True])
@pytest.mark.parametrize("case", _LIGHT_PAIRS)
def test_light_damping_below_the_eigenvalue_round_off(case, numpy_path, monkeypatch):
    """Three branches relaxing 1e9 times faster than the contact damp its
    oscillation by a = b_eff/(2m), b_eff = sum k_i tau_i, some 1e-11 of its
    frequency: below the eigenvalue solver's round-off (eps times the fastest
    root), which gave the pair a decay rate of the wrong sign (a growing
    oscillation), and the search ran into its grid-point RuntimeError or for
    more than 60 CPU-s.  From rest under gravity the layer is the
    Kelvin-Voigt one (kinf, b_eff) to ~(omega tau)^2: x = c (1 - exp(-a t)
    (cos w t + (a/w) sin w t)), c = m g/kinf, no rebound, whose maximum
    c (1 + exp(-a pi/w)) is at pi/w (the force's too, to ~a/w)."""
    kinf, k, tau, m, g, sep = case
    if numpy_path:
        monkeypatch.setenv("VISCOIMPACT_NO_NUMBA", "1")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = vi.impact(vi.Prony(kinf, k, tau), m, 5e-324, g=g, separation=sep)
    b_eff = sum(ki * ti for ki, ti in zip(k, tau))
    a = b_eff / (2 * m)
    w = math.sqrt(kinf / m - a * a)
    c = m * g / kinf
    assert not bool(r.rebound) and float(r.duration) == math.inf
    assert float(r.restitution) == 0.0
    xm = c * (1 + math.exp(-a * math.pi / w))
    assert float(r.max_displacement) == pytest.approx(xm, rel=1e-13)
    assert float(r.time_of_max_displacement) == pytest.approx(math.pi / w, rel=1e-9)
    assert float(r.max_force) == pytest.approx(kinf * xm, rel=1e-9)
    assert float(r.time_of_max_force) == pytest.approx(math.pi / w, rel=1e-6)


def test_light_pair_decay_rate_against_40_digits():
    """The refined pair of input 9175 against mpmath's root of the
    characteristic function (40 digits): the decay rate to 1e-12 of itself
    (np.linalg.eigvals alone: +8.6e-10 for -4.9e-11, in the time unit
    sqrt(m/k0))."""
    mp = pytest.importorskip("mpmath")
    from viscoimpact.solvers.linear import LinearImpactSolution
    kinf, k, tau, m = 7461570.28, [415923.657] * 3, [1.17876, 0.003117, 1.29663], 1.262e25
    sig = math.sqrt((kinf + sum(k)) / m)
    kap = kinf / m / sig ** 2
    ki = [x / m / sig ** 2 for x in k]
    li = [1 / t / sig for t in tau]
    with mp.workdps(40):
        def f(s):
            return s * s + kap + s * sum(mp.mpf(a) / (s + mp.mpf(b)) for a, b in zip(ki, li))
        true = mp.findroot(f, mp.mpc(0, math.sqrt(kap)))
    roots = np.array([[complex(-1e-9, float(true.imag)), complex(-1e-9, -float(true.imag)), -1.0]])
    out = LinearImpactSolution._refine_light_pairs(
        roots, 1, np.zeros((1, 1)), np.full((1, 1), kap), np.array(ki)[None, None, :],
        np.array(li)[None, None, :])
    assert out[0, 0].real == pytest.approx(float(true.real), rel=1e-12)
    assert out[0, 0].imag == pytest.approx(float(true.imag), rel=1e-15)
    assert out[0, 1] == np.conj(out[0, 0]) and out[0, 2] == -1.0


@pytest.mark.parametrize("numpy_path", [False, True])
def test_drop_test_with_a_branch_far_faster_than_the_contact(numpy_path, monkeypatch):
    """fuzz_library seed 157, input 69330: a standard solid whose branch
    relaxes 1e92 times faster than the contact (tau = 3.2e-96 s).  From the
    second bounce on (a disturbed layer) the branch force's partial fractions
    gave 1.6e60 N for ~1e-91 N, then the surface ran away: "the impactor did
    not meet the layer again" (RuntimeError), and max_force 1.6e141 N before
    that.  The branch is its dashpot k tau (1.7e-90 N s/m): the layer is
    elastic to round-off, x = c (1 - cos wt) + (v0/w) sin wt under gravity,
    c = m g/kinf: every bounce lasts (2 pi - 2 phi)/w, phi = atan2(v0/w, c),
    peaks at kinf (c + hypot(c, v0/w)), rebounds with e = 1 and flies 2 v0/g."""
    if numpy_path:
        monkeypatch.setenv("VISCOIMPACT_NO_NUMBA", "1")
    k0, kinf, tau = 543578.6326827785, 153088.11190299285, 3.1829734721343534e-96
    m, h0, g = 0.08131643009338606, 0.001526669905328551, 9.80665
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = vi.drop_test(vi.StandardSolid(k0, kinf, tau), m, h0=h0, g=g, max_bounces=4,
                           min_velocity=0.07915788109190172)
    v0 = math.sqrt(2 * g * h0)
    w, c = math.sqrt(kinf / m), m * g / kinf
    phi = math.atan2(v0 / w, c)
    assert res.outcome == "max_bounces" and len(res.bounces) == 4
    for bo in res.bounces:
        assert bo.restitution == pytest.approx(1.0, abs=1e-12)
        assert bo.duration == pytest.approx((2 * math.pi - 2 * phi) / w, rel=1e-12)
        assert bo.max_force == pytest.approx(kinf * (c + math.hypot(c, v0 / w)), rel=1e-12)
        assert bo.flight_time == pytest.approx(2 * v0 / g, rel=1e-11)


def test_restitution_variants_of_an_impact_beyond_the_double_range_warn_never():
    """fuzz_library seed 157, input 83228: g = 1.8e308 on a Kelvin-Voigt layer
    (no rebound): restitution_impulse and restitution_energy evaluated the
    separation state of every case, whose derivative overflowed ("overflow
    encountered in subtract" escaped).  Without rebound they are 0."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = vi.impact(vi.KelvinVoigt(17739.144515541022, 2.0697097466002594),
                      0.027602102734357, 0.013020515400099115, g=1.7976931348623157e308)
        assert not bool(r.rebound)
        assert float(r.restitution_impulse) == 0.0 and float(r.restitution_energy) == 0.0


def _kv_touch_reference(b, sep):
    """40-digit end of contact and restitution of KelvinVoigt(1, b), m = 1 kg,
    v0 = 1e-9 m/s, g = 1 m/s^2 from its closed-form history
    x = c (1 - exp(-a t) (cos wt + (a/w) sin wt)) + (v0/w) exp(-a t) sin wt,
    c = m g/k (the ``force`` target F = k x + b x'); None without a crossing."""
    mp = pytest.importorskip("mpmath")
    with mp.workdps(40):
        K, B, V = mp.mpf(1), mp.mpf(b), mp.mpf("1e-9")
        a = B / 2
        w = mp.sqrt(K - a * a)

        def x(t):
            return 1 - mp.e ** (-a * t) * (mp.cos(w * t) + a / w * mp.sin(w * t)) + \
                V / w * mp.e ** (-a * t) * mp.sin(w * t)

        def f(t):
            return x(t) if sep == "overlap" else K * x(t) + B * mp.diff(x, t)
        tmin = mp.findroot(lambda t: mp.diff(f, t), 2 * mp.pi / w)
        if f(tmin) >= 0:
            return None
        tc = mp.findroot(f, (tmin - mp.mpf("1e-8"), tmin), solver="anderson")
        return float(tc), float(-mp.diff(x, tc) / V)


@pytest.mark.parametrize("numpy_path", [False, True])
@pytest.mark.parametrize("sep", ["overlap", "force"])
@pytest.mark.parametrize("b", [4.8e-20, 2.1e-19])
def test_a_rebound_decided_below_the_round_off_of_the_history(b, sep, numpy_path, monkeypatch):
    """v0 = 1e-9 m/s on a layer loaded by m g = 1 N with k = 1 N/m: the
    penetration returns after one period to -(v0 w/g)^2/2 c ~ -5e-19 m on
    c = 1 m, below the round-off of the history (c and the amplitude cancel).
    The search saw a touch: with the force convention it hung at its grid
    bound, with the overlap convention it proved "no rebound" within its
    round-off tolerance -- a wrong answer: with b = 4.8e-20 N s/m (30 % of the
    impact energy dissipated in the period) the impactor leaves with
    e = 0.8357.  The energy balance (solvers.touch) decides it; with b =
    2.1e-19 the damping wins and there is no rebound.  Against 40 digits."""
    if numpy_path:
        monkeypatch.setenv("VISCOIMPACT_NO_NUMBA", "1")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = vi.impact(vi.KelvinVoigt(1.0, b), 1.0, 1e-9, g=1.0, separation=sep)
    ref = _kv_touch_reference(b, sep)
    if ref is None:
        assert not bool(r.rebound) and float(r.restitution) == 0.0
    else:
        assert float(r.duration) == pytest.approx(ref[0], rel=1e-14)
        assert float(r.restitution) == pytest.approx(ref[1], rel=1e-12)
    assert float(r.max_displacement) == pytest.approx(2.0, rel=1e-12)
    assert float(r.time_of_max_displacement) == pytest.approx(math.pi, rel=1e-9)


@pytest.mark.parametrize("numpy_path", [False, True])
@pytest.mark.parametrize("sep", ["force", "overlap"])
def test_far_rates_rebound_below_round_off(sep, numpy_path, monkeypatch):
    """fuzz_library seed 157, input 16875 (force: the grid-point RuntimeError
    after > 60 CPU-s; overlap: "no rebound").  The branches relax 1e44 times
    faster than the contact (a dashpot of 7e-29 N s/m): the layer is the
    spring kinf, x = c (1 - cos wt) + (v0/w) sin wt, which returns to
    -(v0/w)^2/(2c) = -1.7 m on c = 6.4e23 m after (2 pi - 2 phi)/w,
    phi = atan2(v0/w, c), with e = 1."""
    if numpy_path:
        monkeypatch.setenv("VISCOIMPACT_NO_NUMBA", "1")
    kinf, k = 515.1567148575956, [151.61686415006162] * 2
    tau = [2.2080900904116776e-31, 2.4288990994528455e-31]
    m, g, v0 = 2.4190108141340226e+28, 0.013596947486825673, 0.21451297054295554
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = vi.impact(vi.Prony(kinf, k, tau), m, v0, g=g, separation=sep)
    w, c = math.sqrt(kinf / m), m * g / kinf
    phi = math.atan2(v0 / w, c)
    assert float(r.duration) == pytest.approx((2 * math.pi - 2 * phi) / w, rel=1e-14)
    assert float(r.restitution) == pytest.approx(1.0, abs=1e-12)
    assert float(r.max_displacement) == pytest.approx(c + math.hypot(c, v0 / w), rel=1e-12)
    assert float(r.time_of_max_displacement) == pytest.approx((math.pi - phi) / w, rel=1e-12)
    assert float(r.max_force) == pytest.approx(kinf * (c + math.hypot(c, v0 / w)), rel=1e-12)


@pytest.mark.parametrize("numpy_path", [False, True])
def test_penetration_starts_at_zero_despite_residues_1e33_apart(numpy_path, monkeypatch):
    """fuzz_library seed 160, input 24228: branches relaxing 1e33 times faster
    than the contact, and a dashpot that overdamps it (overlap, no gravity).
    The two slow residues (+-1.07) cancel at t = 0 to 3e-14 instead of 0, the
    penetration rises as v0 t below that, and the search took the first point
    for a crossing: duration 8.8e57 s with restitution -1 (the tolerance of a
    crossing is now widened to the round-off that t = 0 shows).  The layer is
    the overdamped Kelvin-Voigt (kinf, b + sum k_i tau_i): x = v0 (e^{r1 t} -
    e^{r2 t})/(r1 - r2), which never returns to 0 (no rebound) and peaks at
    t_m = ln(r2/r1)/(r1 - r2)."""
    if numpy_path:
        monkeypatch.setenv("VISCOIMPACT_NO_NUMBA", "1")
    kinf, k = 99766.60869424122, [43018.04089058232] * 3
    tau = [4.626523744811936e+40, 5.089176119293131e+40, 4.5644531314759e+40]
    b, m, v0 = 1.795601285293696e+79, 5.093118013329171e+152, 0.010128760365245808
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = vi.impact(vi.Prony(kinf, k, tau, b=b), m, v0, separation="overlap")
    c = b + sum(ki * ti for ki, ti in zip(k, tau))
    disc = math.sqrt((c / (2 * m)) ** 2 - kinf / m)
    r1, r2 = -c / (2 * m) + disc, -c / (2 * m) - disc
    tm = math.log(r2 / r1) / (r1 - r2)
    assert not bool(r.rebound) and float(r.restitution) == 0.0
    assert float(r.time_of_max_displacement) == pytest.approx(tm, rel=1e-9)
    assert float(r.max_displacement) == pytest.approx(
        v0 * (math.exp(r1 * tm) - math.exp(r2 * tm)) / (r1 - r2), rel=1e-9)


_CREEPS = [   # (kinf, k, tau, b, m, v0): fuzz_library seed 162 input 20721, seed 163 input 1209
    (7114.290212527246, [7624.79582632876] * 2, [12366137410812.988, 13058009755489.834],
     1.327528716281641e+58, 7.379312610781425e+110, 4.155272519336911),
    (1995.172384710523, [665.2118317273988] * 3,
     [127.07753159223323, 4.753527320373929, 3.464558674038451], 7.295214463786307e+47,
     9.129817177015418e+90, 5e-324),
]


@pytest.mark.parametrize("numpy_path", [False, True])
@pytest.mark.parametrize("case", _CREEPS)
def test_creep_under_gravity_with_residues_far_apart(case, numpy_path, monkeypatch):
    """A correction of x(0) tried for the test above left the early samples of
    these overdamped creeps exactly 0, and the search reported "the contact
    history underflows" (a regression, reverted).  Each layer (branches
    relaxing 1e40 or 1e24 times faster than the contact, overdamped by its
    dashpot) creeps onto its static deflection m g/kinf: no rebound, the
    supremum m g/kinf approached as t -> inf."""
    if numpy_path:
        monkeypatch.setenv("VISCOIMPACT_NO_NUMBA", "1")
    kinf, k, tau, b, m, v0 = case
    g = 9.80665
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = vi.impact(vi.Prony(kinf, k, tau, b=b), m, v0, g=g, separation="overlap")
    assert not bool(r.rebound) and float(r.restitution) == 0.0
    assert float(r.max_displacement) == pytest.approx(m * g / kinf, rel=1e-12)
    assert float(r.time_of_max_displacement) == math.inf


_NEAR_REST_UNDER_HEAVY_LOADS = [   # fuzz_library far_rates, CI slice seed 20260, inputs 66 and 110
    (412.1173186438909, [13.002112203707348] * 3,
     [7.267529118139539e+48, 7.793652104042219e+50, 7.994282029953493e+48],
     1.375114689833752e+174, 9.80665, 4.826530770363463e-07, "overlap"),
    (7946.903725426636, [590.0293686270825] * 3,
     [5.797812357778118e+58, 6.377593593555931e+58, 1.3148577129796515e+61],
     2.137282879505421e+180, 6.083581153240585e+17, 3.2232003587922615e-17, "force"),
]


@pytest.mark.parametrize("case", _NEAR_REST_UNDER_HEAVY_LOADS)
def test_no_rebound_when_the_touch_has_dissipated_more_than_the_impact_brought(case):
    """Branches relaxing ~1e37 times faster than the contact are a dashpot
    of damping ratio ~1e-37; the impact (v0 = sqrt(2 g h0)) brings 1e-176 of
    the static energy (m g)^2/k_inf: the layer swings to 2 m g / k_inf and back
    to a minimum above zero by the dissipation, a round-off touch.  The
    residues (1e-14 of themselves at t = 0) had made it a crossing, with a
    restitution of 5.6e82 and 4.4e98; with the tolerance widened to that
    round-off it is a touch, and the energy balance proves that the contact
    never ends (solvers.touch._never_ends).  Expected values: the undamped
    limit, x_m = 2 m g / k_inf and F_M = 2 m g."""
    kinf, k, tau, m, g, h0, sep = case
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = vi.impact(vi.Prony(kinf, k, tau, b=0.0), m, h0=h0, g=g, separation=sep)
    assert not bool(r.rebound) and float(r.restitution) == 0.0 and math.isinf(float(r.duration))
    assert float(r.max_displacement) == pytest.approx(2 * m * g / kinf, rel=1e-12)
    assert float(r.max_force) == pytest.approx(2 * m * g, rel=1e-12)


@pytest.mark.parametrize("numpy_path", [False, True])
@pytest.mark.parametrize("separation", ["force", "overlap"])
def test_largest_swing_of_a_layer_relaxing_1e12_times_slower_than_it_swings(
        separation, numpy_path, monkeypatch):
    """The open class of guarantees §4 (fuzz_library far_rates): branches
    relaxing 1e12 times slower than the layer oscillates, loaded from near rest
    by gravity.  The static deflection creeps from m g/k0 to m g/kinf while the
    swing decays as slowly: the largest penetration comes ~1e11 periods on, and
    the search walked 400000 grid points to a RuntimeError (> 50 CPU-s).  The
    envelope of the swing settles it (solvers.envelope).  Checked against the
    exact history evaluated densely (not the envelope): around t_m its largest
    value is x_m (to the time resolution of a double there), and in 400 windows of two periods spread over 1e2 .. 1e19 s
    no value exceeds it; the force's largest value is the first swing's,
    2 m g, and the penetration never returns to zero."""
    from viscoimpact.solvers.linear import solve_linear
    if numpy_path:
        monkeypatch.setenv("VISCOIMPACT_NO_NUMBA", "1")
    model = vi.Prony(11972.17, [705.906] * 2, [9.7278e15, 1.07006e16])
    m, v0, g = 8.0077e11, 1.847e-3, 9.80665
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = vi.impact(model, m, v0, g=g, separation=separation)
    assert not bool(r.rebound) and math.isinf(float(r.duration))
    xm, tm = float(r.max_displacement), float(r.time_of_max_displacement)
    _, sol = solve_linear(model, m, v0, g)
    x = sol.x
    w = math.sqrt(float(np.max(x.w2)))
    period = 2 * math.pi / w
    assert tm > 1e10 * period and xm > 1.009 * 2 * m * g / (11972.17 + 2 * 705.906)
    # (at t ~ 1e16 s a double resolves time to ~1 s, 1e-4 rad of the swing:
    # the sampled peaks fall short of the supremum by up to ~1e-11 of it)
    near = tm + period * np.linspace(-3, 3, 60001)
    top = float(np.max(x(near[None, :])))
    assert top <= xm * (1 + 1e-15) and top == pytest.approx(xm, rel=1e-10)
    centres = np.geomspace(1e2, 1e19, 400)
    win = centres[:, None] + period * np.linspace(0, 2, 400)[None, :]
    vals = x(win.reshape(1, -1))
    assert float(np.max(vals)) <= xm * (1 + 1e-12)
    assert float(np.min(vals)) > 0
    assert float(r.max_force) == pytest.approx(2 * m * g, rel=1e-9)


def test_drop_test_of_a_layer_relaxing_1e22_times_slower_than_it_swings():
    """fuzz_library seed 160, input 31477: the same class through drop_test, a
    standard solid with tau = 2^62 s dropped from h0 = 2.4e-321 m (from rest):
    the grid-point RuntimeError; it comes to rest on the layer."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = vi.drop_test(vi.StandardSolid(1203198.02, 918417.41, 2.0 ** 62), 0.0837,
                         h0=2.446e-321)
    assert r.outcome == "rest" and len(r.bounces) == 1


@pytest.mark.parametrize("numpy_path", [False, True])
@pytest.mark.parametrize("sep", ["force", "overlap"])
def test_rebound_of_a_heavy_load_whose_touch_velocity_is_below_round_off(
        sep, numpy_path, monkeypatch):
    """fuzz_library seed 166, input 50700 (overlap: the grid-point hang; force:
    "no rebound", a wrong answer already before the widened tolerance; with
    that tolerance and before it, overlap gave e = 3.8e8).  Branches 1e40
    times faster than the contact are a dashpot b = sum k_i tau_i (damping
    ratio 1e-40); m = 1.7e21 kg under g = 4.6e5 m/s^2 swings about
    c = m g / kinf = 4.2e20 m and returns below zero by (v0/w)^2/(2c) = 1e-10 m.
    The history's velocity carries a round-off 30 times v0, so the energy
    balance takes the touch's exact velocity (0 for overlap, -b a / kinf for
    force).  Reference: the undamped closed form for the end of contact, and
    e^2 = 1 - W/E0 with W = pi b w c^2 dissipated over the one period."""
    if numpy_path:
        monkeypatch.setenv("VISCOIMPACT_NO_NUMBA", "1")
    kinf, k = 1853707.8000048567, [1193674.7267330505] * 3
    tau = [1.5812988413374406e-34, 1.2161493896527343e-32, 1.6234920137736402e-33]
    m, g, v0 = 1.6985765610813338e+21, 456564.9266021232, 0.01085191748684764
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = vi.impact(vi.Prony(kinf, k, tau, b=0.0), m, v0, g=g, separation=sep)
    w, c = math.sqrt(kinf / m), m * g / kinf
    phi = math.atan2(v0 / w, c)
    b = sum(ki * ti for ki, ti in zip(k, tau))
    assert bool(r.rebound)
    assert float(r.duration) == pytest.approx((2 * math.pi - 2 * phi) / w, rel=1e-14)
    e_ref = math.sqrt(1.0 - math.pi * b * w * c * c / (0.5 * m * v0 * v0))
    assert float(r.restitution) == pytest.approx(e_ref, abs=1e-12)
    assert float(r.max_displacement) == pytest.approx(c + math.hypot(c, v0 / w), rel=1e-12)
