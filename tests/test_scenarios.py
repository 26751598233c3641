"""study.design.scenarios: the run matrix is complete, ordered, and its run ids are stable."""

from __future__ import annotations

import math
import re

import pytest

from afsmc.registry import available_controllers, make_controller
from study.config.study_config import (
    ConfigError,
    bundled_configs,
    load_config,
    parse_config,
)
from study.design.scenarios import SCENARIO_COLUMNS, expand_runs

TEXT = """
[study]
name = "matrix"
seed = 5

[[controllers]]
name = "afsmc"

[[controllers]]
label = "afsmc-noadapt"
name = "afsmc"
params = { adaptation_scale = 0 }

[simulation]
T = 2.0
Ts = 0.001
substeps = 2

[axes]
disturbance = [{ label = "none" }, { label = "hum", kind = "noise", amplitude = 0.1, cutoff = 5.0 }]
mass = { m1 = [1.0, 2.0], l = [1.0, 0.5] }
initial_angles = [[0.2, 0.2], [0.3, -0.3], [0.0, 0.0]]
Ts = [0.001, 0.004]
"""


def runs(text: str = TEXT) -> list:
    return expand_runs(parse_config(text, file="matrix.toml"))


def test_full_factorial_in_spec_order() -> None:
    specs = runs()
    assert len(specs) == 2 * 2 * 4 * 3 * 2
    assert [s.index for s in specs] == list(range(len(specs)))
    assert [s.controller.label for s in specs[:48]] == ["afsmc"] * 48
    # the last axis (Ts) varies fastest, the disturbance slowest
    assert [s.scenario.Ts for s in specs[:4]] == [0.001, 0.004, 0.001, 0.004]
    assert [s.scenario.q0 for s in specs[:4:2]] == [(0.2, 0.2), (0.3, -0.3)]
    assert {s.scenario.disturbance.label for s in specs[:24]} == {"none"}
    # the plant's RK4 step stays Ts / substeps of [simulation]
    assert {(s.scenario.Ts, s.substeps) for s in specs} == {(0.001, 2), (0.004, 8)}


def test_run_ids_are_unique_and_deterministic() -> None:
    first, second = runs(), runs()
    ids = [s.run_id for s in first]
    assert len(set(ids)) == len(ids)
    assert ids == [s.run_id for s in second]
    assert all(len(i) == 16 and int(i, 16) >= 0 for i in ids)


def test_run_ids_do_not_depend_on_order() -> None:
    reordered = TEXT.replace("[1.0, 2.0], l = [1.0, 0.5]", "[2.0, 1.0], l = [0.5, 1.0]")
    reordered = reordered.replace(
        "[[0.2, 0.2], [0.3, -0.3], [0.0, 0.0]]", "[[0.0, 0.0], [0.2, 0.2], [0.3, -0.3]]"
    )
    head, tail = reordered.split("[simulation]")
    blocks = head.split("[[controllers]]")
    head = blocks[0] + "[[controllers]]" + blocks[2] + "[[controllers]]" + blocks[1]
    before = {_key(s): s.run_id for s in runs()}
    after = {_key(s): s.run_id for s in runs(head + "[simulation]" + tail)}
    assert before == after
    assert runs(head + "[simulation]" + tail)[0].controller.label == "afsmc-noadapt"


def _key(spec) -> tuple:
    flat = spec.flat()
    return tuple(flat[c] for c in SCENARIO_COLUMNS if c not in ("index", "run_id"))


def test_run_ids_change_with_the_run() -> None:
    base = runs()
    assert {s.run_id for s in base}.isdisjoint(
        s.run_id for s in runs(TEXT.replace("T = 2.0", "T = 3.0"))
    )
    # a new study seed re-draws the noise disturbance only
    reseeded = runs(TEXT.replace("seed = 5", "seed = 6"))
    for old, new in zip(base, reseeded, strict=True):
        same = old.scenario.disturbance.label == "none"
        assert (old.run_id == new.run_id) is same


def test_nominal_runs_store_every_sample() -> None:
    specs = runs()
    nominal = [s for s in specs if s.nominal]
    assert [s.controller.label for s in nominal] == ["afsmc", "afsmc-noadapt"]
    assert all(s.store_every == 1 for s in nominal)
    assert {s.store_every for s in specs if not s.nominal} == {10}
    quiet = runs(TEXT + "\n[output]\ntimeseries = false\n")
    assert {s.store_every for s in quiet} == {0}


def test_flat_row_has_the_scenario_columns() -> None:
    spec = runs()[-1]
    row = spec.flat()
    assert list(row)[: len(SCENARIO_COLUMNS)] == list(SCENARIO_COLUMNS)
    assert row["controller"] == "afsmc-noadapt"
    assert row["param_adaptation_scale"] == 0.0
    assert math.isnan(runs()[0].flat()["param_adaptation_scale"])
    assert row["disturbance"] == "hum"
    assert row["disturbance_kind"] == "noise"
    assert (row["m1_factor"], row["l_factor"], row["m0_factor"]) == (2.0, 0.5, 1.0)
    assert (row["q1_0"], row["q2_0"], row["Ts"], row["T"]) == (0.0, 0.0, 0.004, 2.0)
    assert spec.plant()[1] == pytest.approx(1.0)  # packed (m0, m1, l, g): m1 = 0.5 × 2
    assert spec.x0() == (0.0, 0.0, 0.0, 0.0)


def test_derived_seeds_depend_on_content_not_order() -> None:
    specs = runs()
    seeds = {dict(s.scenario.disturbance.spec).get("seed") for s in specs}
    assert len(seeds - {None}) == 1
    moved = TEXT.replace(
        'disturbance = [{ label = "none" }, { label = "hum", kind = "noise", '
        "amplitude = 0.1, cutoff = 5.0 }]",
        'disturbance = [{ label = "hum", kind = "noise", amplitude = 0.1, '
        'cutoff = 5.0 }, { label = "none" }]',
    )
    assert {dict(s.scenario.disturbance.spec).get("seed") for s in runs(moved)} == seeds


def test_explicit_scenarios_follow_the_factorial() -> None:
    text = TEXT + (
        '\n[[scenarios]]\nlabel = "saturated"\ncontrollers = ["afsmc"]\nu_max = 5.0\n'
        "initial_angles = [0.1, 0.1]\nmeasurement_noise = { q = 0.001 }\n"
        '\n[[scenarios]]\nlabel = "heavy hum"\ndisturbance = "hum"\nmass = { m0 = 2.0 }\n'
    )
    specs = runs(text)
    assert len(specs) == 96 + 3
    afsmc = [s for s in specs if s.controller.label == "afsmc"]
    assert [s.scenario.source for s in afsmc[-2:]] == ["saturated", "heavy hum"]
    assert afsmc[-2].scenario.u_max == 5.0
    assert afsmc[-2].scenario.noise.q == 0.001
    assert afsmc[-2].scenario.noise.seed > 0
    assert specs[-1].scenario.mass.m0 == 2.0
    assert specs[-1].scenario.disturbance.label == "hum"


def test_explicit_scenario_repeating_the_axes_is_an_error() -> None:
    text = TEXT + '\n[[scenarios]]\nlabel = "again"\ninitial_angles = [0.3, -0.3]\nmass = 2.0\n'
    text = text.replace("l = [1.0, 0.5]", "l = [1.0]").replace("Ts = [0.001, 0.004]", "")
    with pytest.raises(ConfigError, match=r"matrix\.toml: scenarios\[0\]: got 'again'"):
        runs(text)


def test_bundled_default_config() -> None:
    config = load_config("default", check_controllers=False)
    specs = expand_runs(config)
    assert len(specs) >= 600
    names = {c.name for c in config.controllers}
    assert {"afsmc", "smc", "lqr", "fsmc"} <= names
    noadapt = next(c for c in config.controllers if c.label == "afsmc-noadapt")
    assert (noadapt.name, noadapt.params) == ("afsmc", {"adaptation_scale": 0})
    assert config.axes is not None
    assert len(config.axes.disturbance) >= 6
    assert [m.m1 for m in config.axes.mass] == [0.5, 0.75, 1.0, 1.5, 2.0]
    assert len(config.axes.initial_angles) == 5
    assert (config.simulation.T, config.simulation.Ts) == (20.0, 0.001)
    assert sum(s.nominal for s in specs) == len(config.controllers)


@pytest.mark.parametrize("name", ["default", "smoke", "ablation", "roa"])
def test_bundled_configs_validate(name: str) -> None:
    config = load_config(name, check_controllers=False)
    needed = {c.name for c in config.controllers}
    if needed <= set(available_controllers()):
        config = load_config(name)  # also builds every controller once
    assert expand_runs(config)


@pytest.mark.parametrize("name", bundled_configs())  # the study configs, not the tune ones
def test_no_scenario_column_of_a_bundled_study_is_nan(name: str) -> None:
    """The scenario columns are identity and pairing keys, and NaN never equals NaN: a NaN
    there (as once the sensor's unused rate cut-off) makes every pair of that study vanish."""
    config = load_config(name, check_controllers=False)
    for spec in expand_runs(config):
        row = spec.flat()
        nan = [c for c in SCENARIO_COLUMNS if isinstance(row.get(c), float) and math.isnan(row[c])]
        assert not nan, (name, spec.scenario.source, nan)


PLANT_TEXT = TEXT.replace(
    "Ts = [0.001, 0.004]\n",
    'Ts = [0.001, 0.004]\nplant = ["paper", "rigid"]\ntrack_limit = [inf, 5.0]\n',
)


def test_plant_and_track_limit_axes_expand_and_enter_the_columns() -> None:
    specs = runs(PLANT_TEXT)
    assert len(specs) == len(runs()) * 4
    # plant varies slowest within a controller, the track limit just before Ts
    n = len(specs) // 2  # per controller
    assert {s.scenario.plant for s in specs[: n // 2]} == {"paper"}
    assert [s.scenario.track_limit for s in specs[:4]] == [math.inf, math.inf, 5.0, 5.0]
    row = specs[-1].flat()
    assert row["plant"] == "rigid"
    assert row["track_limit"] == 5.0
    assert list(row)[: len(SCENARIO_COLUMNS)] == list(SCENARIO_COLUMNS)
    assert specs[-1].settings().track_limit == 5.0
    assert not any(s.nominal for s in specs if s.scenario.plant == "rigid")


def test_default_plant_and_track_keep_the_old_run_ids() -> None:
    """The plant and the track limit enter the canonical spec only when not the defaults."""
    old = [s.run_id for s in runs()]
    explicit = runs(
        TEXT.replace(
            "Ts = [0.001, 0.004]\n", 'Ts = [0.001, 0.004]\nplant = ["paper"]\ntrack_limit = [inf]\n'
        )
    )
    assert [s.run_id for s in explicit] == old
    new = {s.run_id for s in runs(PLANT_TEXT)}
    assert set(old) <= new
    assert len(new) == 4 * len(old)


def test_scenarios_entries_take_a_plant_and_a_track_limit() -> None:
    text = (
        TEXT
        + """
[[scenarios]]
label = "rigid on a 2 m track"
plant = "rigid"
track_limit = 2.0
"""
    )
    extra = [s for s in runs(text) if s.scenario.source == "rigid on a 2 m track"]
    assert len(extra) == 2
    assert {(s.scenario.plant, s.scenario.track_limit) for s in extra} == {("rigid", 2.0)}


@pytest.mark.parametrize(
    ("line", "field"),
    [
        ('plant = ["paper", "flexible"]', "axes.plant[1]"),
        ('plant = ["paper", "paper"]', "axes.plant[1]"),
        ("track_limit = [0.0]", "axes.track_limit[0]"),
    ],
)
def test_bad_plant_or_track_axis_is_named(line: str, field: str) -> None:
    with pytest.raises(ConfigError, match=re.escape(field)):
        runs(TEXT.replace("Ts = [0.001, 0.004]\n", f"Ts = [0.001, 0.004]\n{line}\n"))


def test_the_realism_study_holds_the_paper_case_on_both_plants() -> None:
    specs = expand_runs(load_config("realism"))
    names = {s.controller.name for s in specs}
    pendulum = {
        name
        for name in available_controllers()
        if make_controller(name).plant_family in (None, "pendulum")
    }
    assert pendulum == names  # every controller that serves the pendulum
    labels = {s.controller.label for s in specs}
    assert "afsmc-noadapt" in labels
    for plant in ("paper", "rigid"):
        case = [
            s
            for s in specs
            if s.scenario.plant == plant
            and s.scenario.source == "axes"
            and s.scenario.q0 == (0.2, 0.2)
            and s.scenario.mass.m1 == 1.0
            and s.scenario.noise.q == 0
            and math.isinf(s.scenario.u_max)
            and s.scenario.disturbance.label == "none"
        ]
        assert len(case) == len(labels)
    per_controller = len(specs) // len(labels)
    # the factorial (96 a controller), the two track cases and the real drive and encoder's
    # 30-scenario array; the sample-period sweep adds 7 runs for three controllers only
    assert per_controller <= 130
    design = [s for s in specs if s.scenario.source.startswith("hardware ")]
    assert len(design) == 30 * len(labels)
    assert {s.scenario.plant for s in design} == {"rigid"}
