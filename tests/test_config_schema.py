"""study.config.schema declares the keys the parsers accept, with defaults that match them."""

from __future__ import annotations

import dataclasses
import re

import pytest

from afsmc.hardware.actuator import IDEAL_ACTUATOR
from afsmc.hardware.friction import NO_FRICTION
from afsmc.hardware.sensor import IDEAL_SENSOR
from afsmc.signals.disturbances import Disturbance
from study.config import axes as config_axes
from study.config import controllers as config_controllers
from study.config import sampling
from study.config import study_config as config
from study.config.schema import SCHEMA, render_rst, schema_table
from study.config.validation import ConfigError

PARSER_KEYS = {
    "(top level)": config.SECTIONS,
    "study": config.STUDY_KEYS,
    "controllers": config_controllers.CONTROLLER_KEYS,
    "simulation": config.SIMULATION_KEYS,
    "simulation.reference": config.REFERENCE_KEYS,
    "metrics": config.METRICS_KEYS,
    "output": config.OUTPUT_KEYS,
    "axes": config_axes.AXES_KEYS,
    "axes.disturbance": config_axes.DISTURBANCE_KEYS,
    "axes.mass": config_axes.MASS_KEYS,
    "axes.initial_angles": config_axes.ANGLE_KEYS,
    "axes.measurement_noise": config_axes.NOISE_KEYS,
    "axes.friction": config_axes.FRICTION_KEYS,
    "axes.actuator": config_axes.ACTUATOR_KEYS,
    "axes.sensor": config_axes.SENSOR_KEYS,
    "scenarios": config_axes.SCENARIO_KEYS,
    "sampling": sampling.SAMPLING_KEYS,
    "report": config.REPORT_KEYS,
}


def test_every_parser_table_is_declared_and_nothing_else() -> None:
    assert {table.path for table in SCHEMA} == set(PARSER_KEYS)


@pytest.mark.parametrize("path", sorted(PARSER_KEYS))
def test_declared_keys_equal_the_parsers(path: str) -> None:
    declared = schema_table(path).key_names
    assert sorted(declared) == sorted(PARSER_KEYS[path])
    assert len(set(declared)) == len(declared)


@pytest.mark.parametrize(
    ("section", "keys"),
    [
        ("simulation", config.SIMULATION_KEYS),
        ("metrics", config.METRICS_KEYS),
        ("output", config.OUTPUT_KEYS),
        ("study", config.STUDY_KEYS),
        ("axes", config_axes.AXES_KEYS),
        ("report", config.REPORT_KEYS),
    ],
)
def test_the_parser_rejects_an_unknown_key_listing_these_keys(
    section: str, keys: tuple[str, ...]
) -> None:
    text = f'[[controllers]]\nname = "lqr"\n[{section}]\nbogus = 1\n'
    if section != "axes":
        text += "[axes]\n"
    with pytest.raises(ConfigError, match=re.escape(", ".join(keys))):
        config.parse_config(text, check_controllers=False)


def _default(path: str, key: str) -> str:
    return next(k.default for k in schema_table(path).keys if k.name == key)


@pytest.mark.parametrize(
    ("path", "instance"),
    [
        ("simulation", config.SimulationConfig()),
        ("output", config.OutputConfig()),
    ],
)
def test_declared_defaults_match_the_config_dataclasses(path: str, instance: object) -> None:
    for field in dataclasses.fields(instance):  # type: ignore[arg-type]
        value = getattr(instance, field.name)
        if isinstance(value, (bool, int, float)):
            text = str(value).lower() if isinstance(value, bool) else repr(value)
            assert _default(path, field.name) == text, field.name


def test_declared_disturbance_defaults_match_the_dataclass() -> None:
    default = Disturbance()
    assert _default("axes.disturbance", "kind") == f'"{default.kind}"'
    for key in ("t_on", "width", "frequency", "phase", "cutoff", "components"):
        assert float(_default("axes.disturbance", key)) == getattr(default, key), key


def test_declared_hardware_defaults_match_the_dataclasses() -> None:
    assert float(_default("axes.actuator", "bandwidth")) == IDEAL_ACTUATOR.bandwidth
    assert float(_default("axes.actuator", "rate_limit")) == IDEAL_ACTUATOR.rate_limit
    assert float(_default("axes.sensor", "delay")) == IDEAL_SENSOR.delay
    assert int(_default("axes.sensor", "counts")) == IDEAL_SENSOR.counts
    assert _default("axes.sensor", "rate") == f'"{IDEAL_SENSOR.rate}"'
    assert float(_default("axes.sensor", "rate_cutoff")) == IDEAL_SENSOR.rate_cutoff
    for key in ("carriage_viscous", "carriage_coulomb"):
        assert float(_default("axes.friction", key)) == getattr(NO_FRICTION, key), key


def test_render_has_a_row_per_key() -> None:
    text = render_rst()
    assert text.count(".. list-table::") == len(SCHEMA)
    assert text.count("   * - ``") == sum(len(t.keys) for t in SCHEMA)


def test_unknown_table() -> None:
    with pytest.raises(KeyError, match="no table 'nope'"):
        schema_table("nope")
