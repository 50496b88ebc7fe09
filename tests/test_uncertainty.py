"""Monte Carlo bands (piezocrawl.uncertainty): checked against closed forms.

The expected percentiles come from the normal distribution's own quantiles
(mu +- 1.645 sigma through a prediction linear in the input) and from the closed form
evaluated on the preset robot directly, never from the Monte Carlo itself.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from piezocrawl import closed_forms as cf
from piezocrawl import load_robot
from piezocrawl.errors import ConfigError
from piezocrawl.uncertainty import (
    Distribution,
    PartialFailure,
    band_of,
    check_distributions,
    monte_carlo,
    percentile_error,
)

Z95 = 1.6448536269514722  # the standard normal's 95th percentile
ALPHA_P2 = "actuator_types.P2.free_strain_per_volt"
LENGTH = 0.1


def _tip_per_volt(robot) -> float:
    """Tip height per volt of the first (P2) actuator clamped level in air, without
    gravity: kappa L^2 / 2 (Appendix C's closed form, w = 0), linear in alpha."""
    kappa = float(robot.table.curvature_per_volt[robot.table.actuator_segments][0])
    return cf.free_cantilever_tip_height(kappa, 0.0, LENGTH)


def _tip(case, memory):
    return {"tip_per_V": _tip_per_volt(case.robot)}


def _friction(case, memory):
    """mu m g of the whole strip: linear in mu."""
    return {"friction_N": case.mu * case.robot.total_mass * case.robot.gravity}


def test_a_prediction_linear_in_a_normal_input_gets_the_analytic_band():
    relative = 0.26
    d = Distribution(ALPHA_P2, "normal", relative, relative=True, source="test")
    mc = monte_carlo(_tip, [d], n=200, seed=3)
    t0 = _tip_per_volt(load_robot("paper"))
    b = mc.band("tip_per_V")
    assert b.samples == 200 and b.failed == 0
    assert b.nominal == pytest.approx(t0, rel=1e-12)
    for got, se, z in ((b.low, b.low_error, -Z95), (b.median, b.median_error, 0.0),
                       (b.high, b.high_error, Z95)):
        expected = t0 * (1 + z * relative)
        assert se > 0
        assert abs(got - expected) < 3 * se, (got, expected, se)


def test_the_standard_error_shrinks_like_one_over_root_n():
    # mu normal about 0.4, sd 0.05: the friction force's percentiles are
    # mu_p m g with mu_p = 0.4 + z_p 0.05; the error of a sample percentile is
    # sqrt(p (1 - p) / N) / density: order -1/2 in N
    d = Distribution("mu", "normal", 0.05, centre=0.4, source="test")
    sizes = np.array([250, 1000, 4000])
    errors = {q: [] for q in ("low", "median", "high")}
    weight = load_robot("paper").total_mass * 9.8
    for n in sizes:
        b = monte_carlo(_friction, [d], n=int(n), seed=11).band("friction_N")
        for q, z in (("low", -Z95), ("median", 0.0), ("high", Z95)):
            got, se = getattr(b, q), getattr(b, f"{q}_error")
            assert abs(got - (0.4 + z * 0.05) * weight) < 3 * se
            errors[q].append(se)
    for q, se in errors.items():
        slope = np.polyfit(np.log(sizes), np.log(se), 1)[0]
        assert -0.65 < slope < -0.35, (q, slope)


def test_the_order_statistic_error_of_a_known_sample():
    # 1000 evenly spaced quantiles of U(0, 1): the 5 % point's rank spread is
    # sqrt(1000 * 0.05 * 0.95) = 6.9 ranks, i.e. ~0.0069 in value
    x = (np.arange(1000) + 0.5) / 1000
    assert percentile_error(x, 0.05) == pytest.approx(math.sqrt(0.05 * 0.95 / 1000), rel=0.1)
    assert math.isnan(percentile_error(x[:1], 0.5))


def test_a_zero_width_distribution_gives_the_nominal_prediction():
    d = Distribution(ALPHA_P2, "normal", 0.0, relative=True, source="test")
    b = monte_carlo(_tip, [d], n=5, seed=0).band("tip_per_V")
    t0 = _tip_per_volt(load_robot("paper"))
    assert b.low == b.median == b.high == pytest.approx(t0, rel=1e-12)
    assert b.low_error == b.high_error == 0.0 and b.samples == 5


def test_uniform_distributions_span_their_half_width():
    d = Distribution("mu", "uniform", 0.1, centre=0.4, source="test")
    mc = monte_carlo(lambda case, memory: {"mu": case.mu}, [d], n=400, seed=2)
    assert mc.inputs.min() > 0.3 and mc.inputs.max() < 0.5
    b = mc.band("mu")
    assert b.low == pytest.approx(0.31, abs=0.002)
    assert b.high == pytest.approx(0.49, abs=0.002)


def test_seeded_runs_reproduce():
    d = [Distribution("mu", "uniform", 0.1, centre=0.4),
         Distribution("mass_factor", "normal", 0.05)]
    runs = [monte_carlo(_friction, d, n=8, seed=s) for s in (5, 5, 6)]
    assert np.array_equal(runs[0].inputs, runs[1].inputs)
    assert np.array_equal(runs[0].outputs["friction_N"], runs[1].outputs["friction_N"])
    assert not np.array_equal(runs[0].inputs, runs[2].inputs)
    assert runs[0].summary()["seed"] == 5


def test_failed_samples_are_counted_and_left_out():
    # a spread of 3 sigma = 100 % reaches negative free strains: those robots are invalid
    d = Distribution(ALPHA_P2, "normal", 0.6, relative=True)
    mc = monte_carlo(_tip, [d], n=40, seed=1)
    b = mc.band("tip_per_V")
    negative = int(np.sum(mc.inputs[:, 0] <= 0))
    assert negative > 0 and b.failed == negative and b.samples == 40 - negative
    assert len(mc.failures) == negative and "free_strain_per_volt" in mc.failures[0][1]
    assert band_of("x", np.array([np.nan, np.inf])).samples == 0


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"parameter": "mu", "kind": "normal", "spread": -0.1}, "'mu'.spread"),
        ({"parameter": "mu", "kind": "normal", "spread": math.nan}, "'mu'.spread"),
        ({"parameter": "mu", "kind": "normal", "spread": math.inf}, "'mu'.spread"),
        ({"parameter": "mu", "kind": "gauss", "spread": 0.1}, "'mu'.kind"),
        ({"parameter": "mu", "kind": "normal", "spread": 0.1, "centre": math.nan},
         "'mu'.centre"),
        ({"parameter": "alpha", "kind": "normal", "spread": 0.1}, "distribution.parameter"),
        ({"parameter": "voltages[3]", "kind": "normal", "spread": 1.0},
         "distribution.parameter"),
    ],
)
def test_bad_distributions_name_the_field(kwargs, field):
    with pytest.raises(ConfigError, match=field.replace(".", r"\.")) as info:
        Distribution(**kwargs)
    assert "allowed" in str(info.value)


def test_bad_runs_name_the_field():
    d = Distribution("mu", "normal", 0.1)
    with pytest.raises(ConfigError, match="given twice"):
        check_distributions([d, d])
    with pytest.raises(ConfigError, match="at least one"):
        check_distributions([])
    with pytest.raises(ConfigError, match="^n: allowed"):
        monte_carlo(_friction, [d], n=0)
    with pytest.raises(ConfigError, match="^seed: allowed"):
        monte_carlo(_friction, [d], n=2, seed=-1)
    bad = Distribution("actuator_types.P9.free_strain_per_volt", "normal", 0.1)
    with pytest.raises(ConfigError, match="no such field"):
        monte_carlo(_tip, [bad], n=2)


@pytest.mark.parametrize("m", [64, 256])
def test_the_percentile_error_is_the_spread_of_repeated_percentiles(m):
    """The standard error of the 5 %, 50 % and 95 % sample points, against their actual
    spread over 2,000 repeated normal samples (np.quantile of each): within 15 % on
    average (measured 1.02-1.05 at 64, 0.98-1.02 at 256). The review found the former
    rank m p, a 1-based rank used as a 0-based index, off by 0.6x-2x at these sizes."""
    rng = np.random.default_rng(7)
    draws = np.sort(rng.normal(size=(2000, m)), axis=1)
    for p in (0.05, 0.5, 0.95):
        spread = np.std(np.quantile(draws, p, axis=1))
        estimate = np.mean([percentile_error(x, p) for x in draws])
        assert estimate / spread == pytest.approx(1.0, abs=0.15), p


def test_a_partial_failure_costs_only_the_predictions_that_failed():
    # two predictions of mu; the second "fails" above mu = 0.4, as one gait of a sample
    # can while its other predictions stand: only the second loses those samples
    def predict(case, memory):
        out = {"mu": case.mu}
        if case.mu > 0.4:
            raise PartialFailure(out, {"twice_mu": "no equilibrium (a test)"})
        return {**out, "twice_mu": 2 * case.mu}

    d = Distribution("mu", "uniform", 0.1, centre=0.4, source="a test")
    mc = monte_carlo(predict, [d], n=40, seed=3)
    above = int(np.sum(mc.inputs[:, 0] > 0.4))
    assert 0 < above < 40
    assert mc.band("mu").failed == 0 and mc.band("mu").samples == 40
    assert mc.band("twice_mu").failed == above
    assert np.array_equal(mc.outputs["twice_mu"][mc.inputs[:, 0] <= 0.4],
                          2 * mc.inputs[mc.inputs[:, 0] <= 0.4, 0])
    assert len(mc.failures) == above and "twice_mu: no equilibrium" in mc.failures[0][1]
    # the nominal (mu = 0.4 exactly) is computed; one above the range fails as NaN
    assert mc.nominal["twice_mu"] == 0.8
    shifted = monte_carlo(predict, [Distribution("mu", "uniform", 0.05, centre=0.5,
                                                 source="a test")], n=8, seed=3)
    assert math.isnan(shifted.nominal["twice_mu"]) and shifted.nominal["mu"] == 0.5
