"""A distribution with a spread of -0.0 is a spread of zero (fuzz/fuzz_library.py
seed 149/150: ``("normal", mean, -0.0)`` passed the ``sd >= 0`` check and numpy's
draws then raised "scale < 0", naming no parameter)."""

import warnings

import viscoimpact as vi


def test_a_negative_zero_spread_is_a_zero_spread():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = vi.monte_carlo(vi.KelvinVoigt, {"k": ("normal", 1e6, -0.0),
                                            "b": ("lognormal", 30.0, -0.0)},
                           n=16, fixed={"m": 0.1, "v0": 1.0}, seed=1)
    one = vi.impact(vi.KelvinVoigt(1e6, 30.0), 0.1, 1.0)
    s = r.summary()["max_force"]
    assert s["std"] == 0.0
    assert s["mean"] == float(one.max_force)
