"""Monte Carlo scenarios: seeded Latin-hypercube draws, their validation (study.config.sampling)."""

from __future__ import annotations

import numpy as np
import pytest

from study.config.sampling import DIMENSIONS, FIXED, parse_sampling, sampled_scenarios
from study.config.study_config import ConfigError, load_config, parse_config
from study.config.validation import Where

BASE = '[[controllers]]\nname = "lqr"\n[simulation]\nT = 1.0\n'


def _sampling(body: str):
    return parse_config(BASE + "[sampling]\n" + body, file="mc.toml", check_controllers=False)


def test_same_seed_same_draws_bit_for_bit_and_in_range():
    table = {"n": 20, "seed": 5, "m1": [0.5, 2.0], "q1_0": [-0.5, 0.5], "phase": [1.0, 1.0]}
    one = parse_sampling(Where("mc.toml", "sampling"), table).draws()
    two = parse_sampling(Where("mc.toml", "sampling"), dict(table)).draws()
    other = parse_sampling(Where("mc.toml", "sampling"), {**table, "seed": 6}).draws()
    assert one.tobytes() == two.tobytes()
    assert not np.array_equal(one, other)
    keys = list(DIMENSIONS)
    m1 = one[:, keys.index("m1")]
    assert m1.min() >= 0.5
    assert m1.max() <= 2.0
    # Latin hypercube: exactly one draw in each of the n equal strata of every sampled range
    strata = np.floor((m1 - 0.5) / 1.5 * 20).astype(int)
    assert sorted(strata) == list(range(20))
    assert np.all(one[:, keys.index("phase")] == 1.0)  # equal ends fix the value
    assert np.all(one[:, keys.index("m0")] == FIXED["m0"])  # not named: fixed


def test_draws_become_explicit_scenarios_for_every_controller():
    config = _sampling("n = 4\nseed = 1\namplitude = [0.1, 0.2]\nm1 = [1.0, 2.0]\n")
    assert [s.label for s in config.scenarios] == ["mc-0000", "mc-0001", "mc-0002", "mc-0003"]
    first = config.scenarios[0]
    assert first.controllers is None
    assert dict(first.disturbance.spec)["kind"] == "sinusoid"
    assert 1.0 <= first.mass.m1 <= 2.0
    again = sampled_scenarios(
        parse_sampling(
            Where("f", "sampling"), {"n": 4, "seed": 1, "amplitude": [0.1, 0.2], "m1": [1.0, 2.0]}
        ),
        1e-3,
    )
    assert again == config.scenarios


def test_bundled_montecarlo_config_runs_every_default_controller():
    mc, default = load_config("montecarlo"), load_config("default")
    assert [c.label for c in mc.controllers] == [c.label for c in default.controllers]
    assert len(mc.scenarios) == 48


@pytest.mark.parametrize(
    ("body", "field", "value"),
    [
        ("seed = 1\n", "sampling", "n"),
        ("n = 0\n", "sampling.n", "0"),
        ("n = 3\nm1 = [2.0, 1.0]\n", "sampling.m1", "[2.0, 1.0]"),
        ("n = 3\nm1 = 1.5\n", "sampling.m1", "1.5"),
        ("n = 3\nm0 = [0.0, 1.0]\n", "sampling.m0[0]", "0.0"),
        ("n = 3\nq1_0 = [-2.0, 0.0]\n", "sampling.q1_0[0]", "-2.0"),
        ("n = 3\nmass = [1, 2]\n", "sampling", "mass"),
    ],
)
def test_bad_sampling_names_file_field_and_value(body, field, value):
    with pytest.raises(ConfigError) as error:
        _sampling(body)
    message = str(error.value)
    assert "mc.toml" in message
    assert field in message
    assert value in message
