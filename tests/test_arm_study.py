"""The bundled arm study and the config checks a second plant brings."""

from __future__ import annotations

import math

import pytest

from afsmc.plants.arm import ARM
from study.config.study_config import ConfigError, load_config, parse_config
from study.design.scenarios import expand_runs, factor_names
from study.store.manifest_record import axis_map, simulation_record

ARM_STUDY = """
[study]
name = "mini-arm"

[[controllers]]
name = "{controller}"
{params}

[simulation]
T = 1.0
reference = "plant"

[axes]
plant = ["arm"]
{axes}
"""


def _config(controller="smc", params='params = { nominal_model = "arm" }', axes=""):
    return parse_config(
        ARM_STUDY.format(controller=controller, params=params, axes=axes), file="arm.toml"
    )


def test_the_bundled_arm_study_runs_every_controller_that_serves_the_arm_on_its_reference():
    config = load_config("arm")
    specs = expand_runs(config)
    assert len(specs) == 10 * 36  # 18 scenarios, each without and with joint friction
    assert {s.scenario.plant for s in specs} == {"arm"}
    assert [f.label for f in config.axes.friction] == ["none", "joint friction"]
    names = {s.controller.name for s in specs}
    assert {"afsmc", "afsmc-cl", "fsmc", "smc", "sta-smc", "lqr", "ctc-arm", "slotine-li"} <= names
    reference = specs[0].reference.as_array()
    assert reference.tolist() == pytest.approx(
        [
            math.pi / 6,
            math.pi / 4,
            2 * math.pi,
            2 * math.pi,
            -math.pi / 2,
            -math.pi / 2,
            math.pi / 6,
            math.pi / 4,
        ]
    )
    assert factor_names(config) == ("me",)
    row = specs[0].flat()
    assert row["me_factor"] in (0.5, 1.0, 2.0)
    nominal = [s for s in specs if s.nominal]
    assert {s.controller.label for s in nominal} == {s.controller.label for s in specs}
    assert all(dict(s.scenario.mass.other)["me"] == 1.0 for s in nominal)
    assert axis_map(config)["mass"]["columns"][-1] == "me_factor"
    record = simulation_record(config)
    assert record["reference"] == "plant"
    assert record["plants"] == ["arm"]
    assert record["plant_origins"]["arm"]["distribution"] == "afsmc-study"
    assert record["plant_references"]["arm"]["offset"] == [math.pi / 6, math.pi / 4]


def test_a_payload_factor_packs_the_arm_and_the_run_ids_keep_the_pendulums():
    specs = expand_runs(_config(axes="mass = { me = [1.0, 2.0] }"))
    light, heavy = specs
    assert light.plant().tolist() == ARM.packed().tolist()
    assert heavy.plant().tolist() == ARM.packed({"me": 2.0}).tolist()
    assert light.run_id != heavy.run_id


@pytest.mark.parametrize(
    ("controller", "params", "axes", "message"),
    [
        ("lqr-carriage", "", "", "'lqr-carriage' serves the 'pendulum' family only"),
        ("smc", "", "", "'smc' serves the 'pendulum' family only"),
        ("slotine-li", "", 'plant = ["paper"]', "'slotine-li' serves the 'arm' family only"),
        ("smc", 'params = { nominal_model = "arm" }', "mass = { m0 = [2.0] }", "mass.m0"),
        ("smc", 'params = { nominal_model = "arm" }', "track_limit = [0.5]", "has no track"),
        ("smc", 'params = { nominal_model = "arm" }', 'plant = ["amr"]', "did you mean 'arm'"),
    ],
)
def test_a_controller_or_axis_the_arm_cannot_take_is_refused_naming_both(
    controller, params, axes, message
):
    text = ARM_STUDY.format(controller=controller, params=params, axes="")
    plant_axis = axes.startswith("plant")
    text = text.replace('plant = ["arm"]', axes) if plant_axis else f"{text}{axes}\n"
    with pytest.raises(ConfigError, match=message):
        expand_runs(parse_config(text, file="arm.toml"))
