"""The actuator and sensor axes, and friction's carriage keys, as a study config plumbs them:
parsed, labelled, refused with the field's path, expanded, in the columns, the identity and
pairing keys and the manifest, kept out of the run ids of the ideal runs, and passed to the
simulator."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import re
from typing import Any

import pandas as pd
import pytest

from afsmc.hardware.actuator import IDEAL_ACTUATOR, Actuator
from afsmc.hardware.friction import NO_FRICTION, Friction
from afsmc.hardware.sensor import IDEAL_SENSOR, Sensor
from afsmc.plants.arm import ARM
from afsmc.plants.registry import register_plant, unregister_plant
from reports.sections.pareto import PAIR_KEYS
from reports.stats.pairing import STUDY_AXES, condition_ratio, pairing_key
from reports.stats.statistics import scenario_columns
from study.config.study_config import parse_config
from study.config.validation import ConfigError
from study.design.scenarios import (
    AXIS_COLUMNS,
    SCENARIO_COLUMNS,
    _canonical,
    count_runs,
    expand_runs,
)
from study.run import execution
from study.store.manifest_record import axis_map
from study.store.run_row import IDENTITY_COLUMNS, identity_mismatch
from study.tune.config import describe_scenario

ACTUATOR_COLUMNS = ("actuator", "actuator_bandwidth", "actuator_rate_limit")
SENSOR_COLUMNS = ("sensor", "delay", "encoder_counts", "rate_estimate", "rate_cutoff")
CARRIAGE_COLUMNS = ("carriage_viscous", "carriage_coulomb")
NEW_COLUMNS = (*CARRIAGE_COLUMNS, *ACTUATOR_COLUMNS, *SENSOR_COLUMNS)

PAPER = """
[[controllers]]
name = "lqr"
[simulation]
T = 1.0
[axes]
"""
"""A study on the paper's pendulum (a carriage; two angles, two rates)."""

ARM_STUDY = """
[[controllers]]
name = "ctc-arm"
[simulation]
T = 1.0
reference = "plant"
[axes]
plant = ["arm"]
"""
"""A study on the arm (no carriage)."""

HARDWARE = """
actuator = [
  { label = "ideal" },
  { label = "slow", bandwidth = 20.0, rate_limit = 500.0 },
  { bandwidth = 50.0 },
]
sensor = [
  {},
  { label = "encoder", delay = 0.002, counts = 4096, rate = "difference", rate_cutoff = inf },
]
"""


def _config(text: str, **kwargs: Any) -> Any:
    return parse_config(text, file="hw.toml", **kwargs)


def test_the_axes_parse_with_default_labels() -> None:
    config = _config(PAPER + HARDWARE)
    assert config.axes is not None
    assert config.axes.actuator == (
        IDEAL_ACTUATOR,
        Actuator(20.0, 500.0, "slow"),
        Actuator(50.0, math.inf, "50 Hz"),
    )
    assert config.axes.sensor[0] == IDEAL_SENSOR
    encoder = config.axes.sensor[1]
    assert encoder == Sensor(0.002, 4096, "difference", math.inf, "encoder")
    assert encoder.active
    assert encoder.estimated


def test_inf_is_toml_s_float_and_an_ideal_entry_is_labelled_ideal() -> None:
    config = _config(PAPER + "actuator = [{ bandwidth = inf, rate_limit = inf }]\n")
    assert config.axes is not None
    assert config.axes.actuator == (IDEAL_ACTUATOR,)
    assert _config(PAPER + "sensor = [{ rate_cutoff = 50.0 }]\n").axes.sensor[0].label == "ideal"


def test_friction_takes_the_carriage_keys() -> None:
    config = _config(PAPER + "friction = [{ carriage_viscous = 4.0, carriage_coulomb = 1.5 }]\n")
    assert config.axes is not None
    (friction,) = config.axes.friction
    assert (friction.carriage_viscous, friction.carriage_coulomb) == (4.0, 1.5)
    assert friction.on_carriage
    assert not friction.on_joints
    assert friction.label == "carriage b 4, c 1.5, w 0.01"


@pytest.mark.parametrize(
    ("line", "message"),
    [
        (
            "actuator = [{ label = 'a', bandwidth = -1 }]",
            r"axes\.actuator\[0\]\.bandwidth: got -1, expected a number > 0 \(Hz; inf for none\)",
        ),
        (
            "actuator = [{ label = 'a' }, { label = 'b', rate_limit = 0 }]",
            r"axes\.actuator\[1\]\.rate_limit: got 0, expected a number > 0",
        ),
        (
            "actuator = [{ bandwidth = 'inf' }]",
            r"axes\.actuator\[0\]\.bandwidth: got 'inf', expected a number > 0",
        ),
        (
            "actuator = [{ label = 'ideal', bandwidth = 10.0 }]",
            r"axes\.actuator\[0\]\.label: got 'ideal', expected a label other than 'ideal'",
        ),
        (
            "actuator = [{ label = 'a', bandwidth = 10.0 }, { label = 'a', bandwidth = 20.0 }]",
            r"axes\.actuator\[1\]\.label: got 'a', expected a label not used",
        ),
        ("actuator = [{ lag = 1 }]", r"axes\.actuator\[0\]\.lag: unknown key"),
        ("actuator = []", r"axes\.actuator: got \[\]"),
        (
            "sensor = [{ label = 'a' }, { label = 'b', delay = -1 }]",
            r"axes\.sensor\[1\]\.delay: got -1, expected a number in \[0, 1\] \(s\)",
        ),
        (
            "sensor = [{ label = 's', counts = 1.5 }]",
            r"axes\.sensor\[0\]\.counts: got 1\.5, expected an int ≥ 0",
        ),
        (
            "sensor = [{ label = 's', rate = 'derived' }]",
            r"axes\.sensor\[0\]\.rate: got 'derived', expected one of 'measured', 'difference'",
        ),
        (
            "sensor = [{ label = 's', rate = 'difference', rate_cutoff = 0 }]",
            r"axes\.sensor\[0\]\.rate_cutoff: got 0, expected a number > 0",
        ),
        (
            "sensor = [{ label = 'ideal', delay = 0.001 }]",
            r"axes\.sensor\[0\]\.label: got 'ideal', expected a label other than 'ideal'",
        ),
        (
            "sensor = [{ label = '' }]",
            r"axes\.sensor\[0\]\.label: got ''",
        ),
        (
            "friction = [{ label = 'c', carriage_viscous = -2 }]",
            r"axes\.friction\[0\]\.carriage_viscous: got -2, expected a number ≥ 0 \(N s/m\)",
        ),
        (
            "friction = [{ label = 'c', carriage_coulomb = nan }]",
            r"axes\.friction\[0\]\.carriage_coulomb: got nan, expected a number ≥ 0 \(N\)",
        ),
    ],
)
def test_bad_entries_are_refused_naming_the_field_path(line: str, message: str) -> None:
    with pytest.raises(ConfigError, match=message) as info:
        _config(PAPER + line + "\n")
    assert str(info.value).startswith("hw.toml: axes.")


def test_a_scenario_takes_an_actuator_and_a_sensor_by_label_or_table() -> None:
    text = (
        PAPER
        + HARDWARE
        + "[[scenarios]]\nlabel = 's1'\nactuator = 'slow'\nsensor = 'encoder'\nu_max = 9.0\n"
        + "[[scenarios]]\nlabel = 's2'\nactuator = { rate_limit = 100.0 }\n"
        + "sensor = { delay = 0.004 }\n"
        + "[[scenarios]]\nlabel = 's3'\nactuator = 'ideal'\nsensor = 'ideal'\nu_max = 20.0\n"
    )
    config = _config(text)
    by_label = {s.label: s for s in config.scenarios}
    assert by_label["s1"].actuator.label == "slow"
    assert by_label["s1"].sensor.label == "encoder"
    assert by_label["s2"].actuator == Actuator(math.inf, 100.0, "100/s")
    assert by_label["s2"].sensor == Sensor(0.004, label="4 ms")
    assert (by_label["s3"].actuator, by_label["s3"].sensor) == (IDEAL_ACTUATOR, IDEAL_SENSOR)
    runs = {s.scenario.source: s.scenario for s in expand_runs(config)}
    assert runs["s2"].actuator.rate_limit == 100.0
    assert runs["s1"].sensor.counts == 4096


@pytest.mark.parametrize(
    ("lines", "message"),
    [
        (
            "[[scenarios]]\nactuator = 'nope'\n",
            r"scenarios\[0\]\.actuator: got 'nope', expected an actuator table or the label of "
            r"an axes\.actuator entry \(ideal\)",
        ),
        (
            "[[scenarios]]\nsensor = 3\n",
            r"scenarios\[0\]\.sensor: got 3, expected a sensor table or the label of an "
            r"axes\.sensor entry \(ideal\)",
        ),
        (
            "[[scenarios]]\nsensor = { delay = 2.0 }\n",
            r"scenarios\[0\]\.sensor\.delay: got 2\.0, expected a number in \[0, 1\]",
        ),
        (
            "[[scenarios]]\nactuator = { label = 'ideal', bandwidth = 5.0 }\n",
            r"scenarios\[0\]\.actuator\.label: got 'ideal'",
        ),
    ],
)
def test_a_scenario_s_bad_actuator_or_sensor_is_named(lines: str, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        _config(PAPER + lines)


def test_the_product_puts_actuator_and_sensor_after_friction_and_before_ts() -> None:
    text = PAPER + HARDWARE + "friction = [{ label = 'none' }, { carriage_viscous = 1.0 }]\n"
    text += "Ts = [0.001, 0.002]\n"
    config = _config(text)
    runs = expand_runs(config)
    assert len(runs) == count_runs(config) == 1 * 2 * 3 * 2 * 2
    order = [
        (
            s.scenario.friction.label,
            s.scenario.actuator.label,
            s.scenario.sensor.label,
            s.scenario.Ts,
        )
        for s in runs
    ]
    frictions = ["none", "carriage b 1, c 0, w 0.01"]
    expected = [
        (f, a, s, Ts)
        for f in frictions
        for a in ("ideal", "slow", "50 Hz")
        for s in ("ideal", "encoder")
        for Ts in (0.001, 0.002)
    ]
    assert order == expected
    assert len({s.run_id for s in runs}) == len(runs)
    nominal = [s for s in runs if s.nominal]
    assert len(nominal) == 1
    assert nominal[0].scenario.actuator == IDEAL_ACTUATOR


def test_the_columns_are_in_the_row_and_in_the_axes() -> None:
    runs = expand_runs(_config(PAPER + HARDWARE))
    assert set(NEW_COLUMNS) <= set(SCENARIO_COLUMNS)
    assert AXIS_COLUMNS["actuator"] == ACTUATOR_COLUMNS
    assert AXIS_COLUMNS["sensor"] == SENSOR_COLUMNS
    assert AXIS_COLUMNS["friction"][-2:] == CARRIAGE_COLUMNS
    names = list(AXIS_COLUMNS)
    assert names.index("friction") < names.index("actuator") < names.index("sensor")
    assert names.index("sensor") < names.index("Ts")
    ideal, encoder = runs[0].flat(), runs[-1].flat()
    assert list(ideal)[: len(SCENARIO_COLUMNS)] == list(SCENARIO_COLUMNS)
    assert (ideal["actuator"], ideal["actuator_bandwidth"], ideal["actuator_rate_limit"]) == (
        "ideal",
        math.inf,
        math.inf,
    )
    assert (ideal["sensor"], ideal["delay"], ideal["encoder_counts"]) == ("ideal", 0.0, 0)
    assert ideal["rate_estimate"] == "measured"
    assert ideal["rate_cutoff"] == 100.0  # the declared default, never NaN (a pairing key)
    assert (ideal["carriage_viscous"], ideal["carriage_coulomb"]) == (0.0, 0.0)
    assert (encoder["actuator"], encoder["actuator_bandwidth"]) == ("50 Hz", 50.0)
    assert (encoder["sensor"], encoder["delay"], encoder["encoder_counts"]) == (
        "encoder",
        0.002,
        4096,
    )
    assert (encoder["rate_estimate"], encoder["rate_cutoff"]) == ("difference", math.inf)


def test_the_identity_and_pairing_keys_hold_the_new_columns() -> None:
    assert set(NEW_COLUMNS) <= set(IDENTITY_COLUMNS)
    assert set(NEW_COLUMNS) <= set(PAIR_KEYS)
    assert STUDY_AXES["actuator"] == ACTUATOR_COLUMNS
    assert STUDY_AXES["sensor"] == SENSOR_COLUMNS
    runs = expand_runs(_config(PAPER + HARDWARE))
    df = pd.DataFrame([{**s.flat(), "success": True, "rms_tail": 1.0 + s.index} for s in runs])
    assert set(NEW_COLUMNS) <= set(pairing_key(df))
    assert set(NEW_COLUMNS) <= set(scenario_columns(df))
    assert not set(ACTUATOR_COLUMNS) & set(pairing_key(df, vary=["actuator"]))
    assert set(SENSOR_COLUMNS) <= set(pairing_key(df, vary=["actuator"]))
    # scenarios that differ only in the actuator are distinct pairing units
    ratio = condition_ratio(df, "rms_tail", "lqr", {"actuator": "ideal"}, {"actuator": "slow"})
    assert ratio.n_total == 2  # one pair per sensor
    # a stored row with another sensor is another run
    row = runs[1].flat()
    assert identity_mismatch(row, runs[1]) is None
    assert identity_mismatch({**row, "encoder_counts": 1024}, runs[1]) == (
        "column 'encoder_counts' is 1024, expected 4096"
    )
    assert "actuator" in (identity_mismatch({**row, "actuator": "slow"}, runs[1]) or "")


def test_ideal_values_keep_the_run_ids() -> None:
    plain = _config(PAPER)
    ideal = _config(
        PAPER
        + "actuator = [{ label = 'ideal', bandwidth = inf }]\nsensor = [{ rate_cutoff = 100.0 }]\n"
        + "friction = [{ label = 'none', carriage_viscous = 0.0, carriage_coulomb = 0 }]\n"
    )
    (run,), (same,) = expand_runs(plain), expand_runs(ideal)
    assert same.scenario.friction == NO_FRICTION
    assert same.run_id == run.run_id
    text = _canonical(same.controller, same.scenario, ideal, same.substeps, same.store_every)
    spec = json.loads(text)
    assert not {"actuator", "sensor", "friction"} & set(spec["scenario"])
    assert "carriage" not in text
    # the run id is the hash of that spec: one without the new keys
    assert hashlib.sha256(text.encode()).hexdigest()[:16] == run.run_id


def test_non_ideal_values_enter_the_spec_and_joint_friction_keeps_its_spec() -> None:
    config = _config(
        PAPER
        + HARDWARE
        + "friction = [{ label = 'joints', viscous = 1.0 },"
        + " { label = 'cart', carriage_coulomb = 2.0 }]\n"
    )
    runs = expand_runs(config)

    def spec(run: Any) -> dict[str, Any]:
        text = _canonical(run.controller, run.scenario, config, run.substeps, run.store_every)
        return dict(json.loads(text)["scenario"])

    joints = next(r for r in runs if r.scenario.friction.label == "joints")
    assert spec(joints)["friction"] == Friction(viscous=1.0, label="joints").spec()
    assert not any(k.startswith("carriage") for k in spec(joints)["friction"])
    assert "actuator" not in spec(joints)
    assert "sensor" not in spec(joints)
    cart = next(
        r
        for r in runs
        if r.scenario.friction.label == "cart"
        and r.scenario.actuator.label == "slow"
        and r.scenario.sensor.label == "encoder"
    )
    cart_spec = spec(cart)
    assert cart_spec["friction"]["carriage_coulomb"] == 2.0
    assert cart_spec["actuator"] == {"label": "slow", "bandwidth": 20.0, "rate_limit": 500.0}
    assert cart_spec["sensor"] == {
        "label": "encoder",
        "delay": 0.002,
        "counts": 4096,
        "rate": "difference",
        "rate_cutoff": "inf",
    }


def test_carriage_friction_is_refused_on_a_plant_without_a_carriage() -> None:
    config = _config(ARM_STUDY + "friction = [{ label = 'none' }, { carriage_viscous = 3.0 }]\n")
    with pytest.raises(
        ConfigError,
        match=r"hw\.toml: axes\.friction\[1\]\.carriage_viscous: got 3\.0, expected 0 "
        r"\(no carriage friction\): plant 'arm' has no carriage",
    ):
        expand_runs(config)
    text = ARM_STUDY + "[[scenarios]]\nlabel = 'c'\nplant = 'arm'\n"
    text += "friction = { carriage_coulomb = 1.0 }\n"
    with pytest.raises(ConfigError, match=r"scenarios\[0\]\.friction\.carriage_coulomb: got 1\.0"):
        expand_runs(_config(text))
    # joint friction on the arm, carriage friction on the pendulum: accepted
    expand_runs(_config(ARM_STUDY + "friction = [{ viscous = 1.0 }]\n"))
    expand_runs(_config(PAPER + "friction = [{ carriage_viscous = 3.0 }]\n"))


@pytest.fixture
def no_rate_sensor() -> Any:
    """The arm with its second rate not measured as a rate: 2 angle, 1 rate states."""
    states = (*ARM.states[:3], dataclasses.replace(ARM.states[3], noise="none"))
    plant = register_plant(dataclasses.replace(ARM, name="arm-one-rate", states=states))
    yield plant
    unregister_plant(plant.name)


@pytest.mark.parametrize(
    ("entry", "field", "value"),
    [("{ counts = 4096 }", "counts", "4096"), ("{ rate = 'difference' }", "rate", "'difference'")],
)
def test_an_encoder_or_estimate_needs_a_rate_per_angle(
    no_rate_sensor: Any, entry: str, field: str, value: str
) -> None:
    assert no_rate_sensor.noise_channels().count(1) == 2
    assert no_rate_sensor.noise_channels().count(2) == 1
    text = ARM_STUDY.replace('["arm"]', '["arm-one-rate"]') + f"sensor = [{{}}, {entry}]\n"
    with pytest.raises(ConfigError) as info:
        expand_runs(_config(text))
    message = str(info.value)
    assert message.startswith(f"hw.toml: axes.sensor[1].{field}: got {value}, expected "), message
    assert "plant 'arm-one-rate' has 2 angle and 1 rate states" in message
    # a delay alone needs no rates; the arm itself has two of each
    expand_runs(_config(text.replace(entry, "{ delay = 0.001 }")))
    expand_runs(_config(ARM_STUDY + f"sensor = [{{}}, {entry}]\n"))


def test_learning_metrics_refuse_an_active_sensor() -> None:
    learning = "[metrics]\nlearning = true\n"
    with pytest.raises(
        ConfigError,
        match=r"hw\.toml: metrics\.learning: got True, expected false with an active sensor "
        r"\(axes\.sensor\[1\]",
    ):
        _config(PAPER + "sensor = [{}, { delay = 0.001 }]\n" + learning)
    with pytest.raises(ConfigError, match=r"metrics\.learning: .*\(scenarios\[0\]\.sensor "):
        _config(PAPER + learning + "[[scenarios]]\nsensor = { counts = 1024 }\n")
    config = _config(PAPER + "sensor = [{}]\nactuator = [{ bandwidth = 10.0 }]\n" + learning)
    assert config.metrics.learning  # the ideal sensor, any actuator: accepted
    with pytest.raises(ConfigError, match=r"metrics\.learning"):  # and at expansion
        expand_runs(
            dataclasses.replace(
                config,
                axes=dataclasses.replace(config.axes, sensor=(Sensor(delay=0.01, label="d"),)),
            )
        )


def test_simulate_spec_passes_the_actuator_and_sensor_only_when_active(monkeypatch) -> None:
    seen: list[dict[str, Any]] = []

    def fake(*args: Any, **kwargs: Any) -> None:
        seen.append(kwargs)

    monkeypatch.setattr(execution, "simulate", fake)
    runs = expand_runs(_config(PAPER + HARDWARE))
    for run in runs:
        execution.simulate_spec(None, run)  # type: ignore[arg-type]
    for run, kwargs in zip(runs, seen, strict=True):
        assert kwargs["friction"] is run.scenario.friction
        if run.scenario.actuator.active:
            assert kwargs["actuator"] is run.scenario.actuator
        else:
            assert "actuator" not in kwargs
        if run.scenario.sensor.active:
            assert kwargs["sensor"] is run.scenario.sensor
        else:
            assert "sensor" not in kwargs
    assert not {"actuator", "sensor"} & set(seen[0])


def test_the_manifest_and_the_tune_labels_record_them() -> None:
    config = _config(
        PAPER + HARDWARE + "[[scenarios]]\nlabel = 'x'\nactuator = { rate_limit = 100.0 }\n"
    )
    axes = axis_map(config)
    assert axes["actuator"]["columns"] == list(ACTUATOR_COLUMNS)
    assert axes["actuator"]["axis"] == [
        ["ideal", math.inf, math.inf],
        ["slow", 20.0, 500.0],
        ["50 Hz", 50.0, math.inf],
    ]
    assert axes["actuator"]["values"][-1] == ["100/s", math.inf, 100.0]
    assert axes["sensor"]["columns"] == list(SENSOR_COLUMNS)
    assert axes["sensor"]["axis"][1] == ["encoder", 0.002, 4096, "difference", math.inf]
    assert len(axes["sensor"]["values"]) == 2  # the scenario's ideal sensor is no new value
    assert len(axes["friction"]["columns"]) == len(axes["friction"]["values"][0]) == 8
    words = describe_scenario(expand_runs(config)[-1].scenario)
    assert re.search(r"actuator '100/s' \(100/s\)", words)
    assert "sensor" not in words
    encoder = next(s.scenario for s in expand_runs(config) if s.scenario.sensor.active)
    assert "sensor 'encoder' (2 ms, 4096 counts, rate diff inf Hz)" in describe_scenario(encoder)
