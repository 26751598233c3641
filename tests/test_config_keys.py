"""A config key declared once (study.config.keys): the parser, the schema and the rendered
reference all follow its declaration."""

from __future__ import annotations

import dataclasses
import re

import pytest

from study.config import keys
from study.config.schema import render_rst, schema_table
from study.config.study_config import ConfigError, parse_config

TEXT = """
[[controllers]]
name = "lqr"

[simulation]
{simulation}

[axes]
initial_angles = [[0.2, 0.2]]
"""


def _parse(simulation: str = ""):
    return parse_config(TEXT.format(simulation=simulation), check_controllers=False)


def _reference_row(text: str, key: str) -> list[str]:
    """The type and default cells of ``key`` in the rendered [simulation] list-table."""
    section = text.split(".. rubric:: [simulation]")[1].split(".. rubric::")[0]
    flat = re.findall(r"^\s+(?:\* )?- (.*)$", section, re.M)
    i = flat.index(f"``{key}``")
    return [flat[i + 1], flat[i + 2].strip("`")]


def test_the_declared_defaults_are_the_parsed_and_documented_ones() -> None:
    config = _parse()
    for name, key in keys.SIMULATION_NUMBERS.items():
        assert getattr(config.simulation, name) == key.default
        assert (
            schema_table("simulation")
            .keys[[k.name for k in schema_table("simulation").keys].index(name)]
            .default
            == key.default_text()
        )
    assert _reference_row(render_rst(), "T") == ["number > 0", "20.0"]


def test_one_changed_default_moves_the_parser_the_schema_and_the_docs(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Once, the parser's T = 20 was one of four copies: changing it to 10 passed every
    config test. Now there is one declaration, and all three read it."""
    changed = dataclasses.replace(keys.SIMULATION_NUMBERS["T"], default=10.0)
    monkeypatch.setitem(keys.SIMULATION_NUMBERS, "T", changed)
    assert _parse().simulation.T == 10.0
    described = {k.name: k for k in schema_table("simulation").keys}
    assert described["T"].default == "10.0"
    assert _reference_row(render_rst(), "T") == ["number > 0", "10.0"]


def test_a_changed_bound_moves_the_parser_and_the_schema(monkeypatch: pytest.MonkeyPatch) -> None:
    changed = dataclasses.replace(keys.SIMULATION_NUMBERS["substeps"], maximum=4)
    monkeypatch.setitem(keys.SIMULATION_NUMBERS, "substeps", changed)
    with pytest.raises(
        ConfigError, match=r"simulation\.substeps: got 5, expected an integer ≥ 1 and ≤ 4"
    ):
        _parse("substeps = 5")
    assert {k.name: k for k in schema_table("simulation").keys}["substeps"].type == "int in [1, 4]"


@pytest.mark.parametrize(
    ("line", "message"),
    [
        ("T = -1", r"simulation\.T: got -1, expected a number > 0"),
        ("T = 1.0\nTs = 2.0", r"simulation\.Ts: got 2\.0, expected a number > 0 and ≤ 1"),
        ("substeps = 0", r"simulation\.substeps: got 0, expected an integer ≥ 1"),
        ("substeps = 1.5", r"simulation\.substeps: got 1\.5, expected an integer"),
    ],
)
def test_a_bad_value_is_refused_by_the_declared_rule(line: str, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        _parse(line)


def test_the_type_text_states_the_bounds() -> None:
    declared = keys.SIMULATION_NUMBERS
    assert declared["T"].type_text() == "number > 0"
    assert declared["Ts"].type_text() == "number in (0, T]"
    assert declared["substeps"].type_text().startswith("int in [1, ")
    assert declared["Ts"].default_text() == "0.001"


def test_errors_carry_their_field_and_the_config_points_at_it() -> None:
    """The config once found the offending field again by matching the message text; a
    parameter or disturbance error now carries it."""
    from afsmc.registry import make_controller
    from afsmc.signals.disturbances import Disturbance, DisturbanceError
    from afsmc.validation import ParameterError

    with pytest.raises(DisturbanceError) as disturbance:
        Disturbance(kind="step", t_on=-1.0)
    assert (disturbance.value.field, disturbance.value.value) == ("t_on", -1.0)
    with pytest.raises(ParameterError) as parameter:
        make_controller("smc", K=-1.0)
    assert (parameter.value.owner, parameter.value.field) == ("smc", "K")
    text = TEXT.format(simulation="")
    text = text.replace('name = "lqr"', 'name = "smc"\nparams = { K = -1.0, alpha1 = 2.0 }')
    with pytest.raises(ConfigError) as config:
        parse_config(text)
    assert config.value.field.endswith("params.K")


def test_the_field_carrying_errors_survive_a_pickle() -> None:
    """A worker's error reaches the parent process pickled; rebuilt from its message alone, an
    error whose constructor takes its fields would fail to unpickle."""
    import pickle

    from afsmc.hardware.actuator import ActuatorError
    from afsmc.hardware.friction import FrictionError
    from afsmc.hardware.sensor import SensorError
    from afsmc.signals.disturbances import DisturbanceError
    from afsmc.validation import ParameterError, ParameterTypeError

    errors = [
        ParameterError("smc", "K", -1.0, "values ≥ 0"),
        ParameterTypeError("smc", "integral_surface", 1, "a bool"),
        DisturbanceError("t_on", -1.0, "a number ≥ 0"),
        FrictionError("friction", "width", 0.0, "a number > 0"),
        ActuatorError("actuator", "bandwidth", 0, "a number > 0"),
        SensorError("sensor", "delay", -1, "a number in [0, 1]"),
    ]
    for error in errors:
        again = pickle.loads(pickle.dumps(error))
        assert type(again) is type(error)
        assert str(again) == str(error)
        assert (again.field, again.value) == (error.field, error.value)
