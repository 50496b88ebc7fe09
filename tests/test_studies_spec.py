"""Study specs and designs (issue #14): the issue's example verbatim, every mistake an
error naming its field, and the designs' row counts, order and marginal properties."""

import itertools
import math

import numpy as np
import pytest

from piezocrawl.errors import ConfigError
from piezocrawl.studies import design_size, design_values, load_spec, spec_from_dict

ISSUE_EXAMPLE = """\
robot = "paper"
design = "grid"                       # grid | random | lhs | sobol
outputs = ["max_height_m", "asymmetry", "per_cycle_m"]
[vary]
"voltages[3]" = { values = [0, 500, 1000] }   # physical volts of actuator #3
mu = { min = 0.2, max = 0.6, n = 3 }
"""


def test_the_issue_example_loads_verbatim(tmp_path):
    path = tmp_path / "spec.toml"
    path.write_text(ISSUE_EXAMPLE)
    spec = load_spec(path)
    assert spec.names == ("voltages[3]", "mu")
    assert spec.outputs == ("max_height_m", "asymmetry", "per_cycle_m")
    assert design_size(spec) == 9


def test_grid_rows_are_the_product_first_parameter_slowest():
    spec = spec_from_dict({
        "outputs": ["max_height_m"],
        "vary": {"voltages[3]": {"values": [0, 500, 1000]}, "mu": {"min": 0.2, "max": 0.6, "n": 3},
                 "end_mass": {"min": 1e-3, "max": 1e-1, "n": 3, "log": True}},
    })
    expected = list(itertools.product([0, 500, 1000], [0.2, 0.4, 0.6], [1e-3, 1e-2, 1e-1]))
    assert design_values(spec) == pytest.approx(np.array(expected), rel=1e-12)


def _random(design, n, **extra):
    return spec_from_dict({
        "design": design, "samples": n, "seed": 7, "outputs": ["max_height_m"],
        "vary": {"mu": {"min": 0.2, "max": 0.6},
                 "end_mass": {"min": 1e-4, "max": 1e-2, "log": True},
                 "voltages[1]": {"values": [0.0, 100.0, 300.0]}, **extra},
    })


@pytest.mark.parametrize("design", ["lhs", "sobol"])
def test_stratified_designs_put_one_point_in_every_stratum(design):
    """A Latin hypercube of n points, and the first 2^m points of a (scrambled) Sobol
    sequence, have exactly one point in each of the n equal strata of every parameter's
    range (log-uniform ranges: strata equal in log)."""
    n = 64
    v = design_values(_random(design, n))
    mu_strata = np.floor((v[:, 0] - 0.2) / 0.4 * n).astype(int)
    log_strata = np.floor((np.log(v[:, 1]) - math.log(1e-4)) / math.log(100) * n).astype(int)
    assert sorted(mu_strata) == list(range(n)) and sorted(log_strata) == list(range(n))
    # a list of values: each taken for its share of the strata (64 / 3 -> 21 or 22 times)
    counts = [int(np.sum(v[:, 2] == x)) for x in (0.0, 100.0, 300.0)]
    assert sum(counts) == n and min(counts) >= 21


def test_random_design_is_seeded_and_uniform():
    a, b = design_values(_random("random", 4000)), design_values(_random("random", 4000))
    assert np.array_equal(a, b)
    assert a[:, 0].min() >= 0.2 and a[:, 0].max() <= 0.6
    # uniform on [0.2, 0.6]: mean 0.4, standard error 0.4 / sqrt(12 * 4000) = 0.0018
    assert abs(a[:, 0].mean() - 0.4) < 5 * 0.0018
    assert abs(np.log(a[:, 1]).mean() - math.log(1e-3)) < 5 * math.log(100) / math.sqrt(12 * 4000)


@pytest.mark.parametrize(
    "data, words",
    [
        ({"vary": {"mu": {"min": 0.2, "max": 0.6, "n": 3}}, "outputs": ["speed"]},
         "outputs: unknown ['speed']"),
        ({"vary": {"muu": {"values": [1]}}}, "unknown parameter 'muu'"),
        ({"vary": {"mu": {"min": math.nan, "max": 0.6, "n": 3}}},
         "vary.'mu'.min: expected a finite"),
        ({"vary": {"mu": {"min": 0.6, "max": 0.2, "n": 3}}}, "min (0.6) must not exceed max"),
        ({"vary": {"mu": {"min": 0.2, "max": 0.6, "n": -1}}}, "vary.'mu'.n (points of the grid)"),
        ({"vary": {"mu": {"min": 0.2, "max": 0.6}}}, "vary.'mu'.n (points of the grid)"),
        ({"vary": {"mu": {"min": 0.2, "max": 0.6, "n": 2, "step": 1}}},
         "unknown field(s) ['step']"),
        ({"vary": {"mu": {"values": [0.3]}}, "samples": 4}, "samples: only for the random"),
        ({"vary": {"mu": {"values": [0.3]}}, "design": "lhs"}, "samples: design 'lhs' needs"),
        ({"vary": {"mu": {"values": [0.3]}}, "design": "halton"}, "design: allowed grid"),
        ({"vary": {"mu": {"values": [0.3]}}, "robot": "nope"}, "robot: 'nope' is neither"),
        ({"vary": {"mu": {"values": [0.3]}}, "colour": 1}, "spec: unknown field(s) ['colour']"),
        ({"vary": {"mu": {"values": [0.3]}}, "fixed": {"mu": -1.0}}, "fixed.mu: -1.0 is outside"),
        ({"vary": {"mu": {"values": [0.3]}}, "fixed": {"ground": "ice"}}, "fixed.ground: allowed"),
        ({"vary": {"mu": {"values": [0.3]}}, "fixed": {"cycles": 1}}, "fixed.cycles: allowed"),
        ({"vary": {}}, "vary: needs at least one parameter"),
        ({"vary": {"segments[0].length": {"values": [0.1]}}}, "indices from 1"),
        ({"vary": {"mu": {"values": [0.3], "unit": "um"}}}, "only robot-file fields take a unit"),
        ({"vary": {"mu": {"values": [10**400]}}}, "an integer of 401 digits"),
        # the paper robot has 5 actuators: refused when the spec is read, not per row
        ({"vary": {"voltages[6]": {"values": [0.0]}}},
         "vary.'voltages[6]': index 6 out of range (allowed 1..5)"),
        ({"vary": {"gait[2][6]": {"values": [0.0]}}}, "index 6 out of range (allowed 1..5)"),
        ({"vary": {"mu": {"values": [0.3]}}, "fixed": {"voltages": [0.0, 0.0, 0.0]}},
         "fixed.voltages: expected 5 values"),
    ],
)
def test_every_mistake_names_its_field(data, words):
    data = {"outputs": ["max_height_m"], **data}
    with pytest.raises(ConfigError) as exc:
        spec_from_dict(data)
    assert words in str(exc.value)


def test_a_spec_file_that_is_not_toml_is_refused(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("robot = \n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_spec(path)
