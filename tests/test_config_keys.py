"""A config key declared once (study.config.declarations): the parser, the schema and the
rendered reference all follow its declaration."""

from __future__ import annotations

import dataclasses
import inspect
import math
import re
from typing import Any

import pytest

from study.config import declarations
from study.config.declarations import DECLARED, declared
from study.config.keys import BoolKey, NumberKey, RangeKey, StringKey
from study.config.schema import SCHEMA, declared_key, render_rst, schema, schema_table
from study.config.study_config import REFERENCES, ConfigError, StudyConfig, parse_config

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


def _reference_row(text: str, key: str, path: str = "simulation") -> list[str]:
    """The type and default cells of ``key`` in the rendered list-table of ``path``."""
    table = schema_table(path)
    title = f"[[{path}]]" if table.form == "array of tables" else f"[{path}]"
    section = text.split(f".. rubric:: {title}\n")[1].split(".. rubric::")[0]
    flat = re.findall(r"^\s+(?:\* )?- (.*)$", section, re.M)
    i = flat.index(f"``{key}``")
    return [flat[i + 1], flat[i + 2].strip("`*")]


def test_the_declared_defaults_are_the_parsed_and_documented_ones() -> None:
    config = _parse()
    for name in ("T", "Ts", "substeps"):
        key = declared(declarations.SIMULATION, name, NumberKey)
        assert getattr(config.simulation, name) == key.default
        described = {k.name: k for k in schema_table("simulation").keys}
        assert described[name].default == key.default_text()
    assert _reference_row(render_rst(), "T") == ["number > 0", "20.0"]


def test_one_changed_default_moves_the_parser_the_schema_and_the_docs(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Once, the parser's T = 20 was one of four copies: changing it to 10 passed every
    config test. Now there is one declaration, and all three read it."""
    changed = dataclasses.replace(declarations.SIMULATION["T"], default=10.0)
    monkeypatch.setitem(declarations.SIMULATION, "T", changed)
    assert _parse().simulation.T == 10.0
    described = {k.name: k for k in schema_table("simulation").keys}
    assert described["T"].default == "10.0"
    assert _reference_row(render_rst(), "T") == ["number > 0", "10.0"]


_SAMPLING = "[sampling]\nn = 3\namplitude = [0.0, 0.3]\n{line}\n"
_NOISE = "[axes]\nmeasurement_noise = [{{ qdot = 0.02{line} }}]\n"
_REPORT = "[axes]\ninitial_angles = [[0.2, 0.2], [0.1, 0.1]]\n[report]\n{line}\n"

CHANGED_DEFAULTS: list[tuple[str, str, Any, str, str]] = [
    # (table, key, the declaration's new default, the config around the key, the key's line)
    ("study", "seed", 7, "[study]\n{line}\n[axes]\n", "seed = 7"),
    ("study", "description", "about", "[study]\n{line}\n[axes]\n", 'description = "about"'),
    ("simulation", "substeps", 2, "[simulation]\n{line}\n[axes]\n", "substeps = 2"),
    ("simulation", "tail_start", 1.5, "[simulation]\n{line}\n[axes]\n", "tail_start = 1.5"),
    (
        "simulation",
        "reference",
        "exciting",
        "[simulation]\n{line}\n[axes]\n",
        'reference = "exciting"',
    ),
    ("metrics", "settle_band", 0.03, "[metrics]\n{line}\n[axes]\n", "settle_band = 0.03"),
    ("metrics", "learning", True, "[metrics]\n{line}\n[axes]\n", "learning = true"),
    ("output", "store_every", 4, "[output]\n{line}\n[axes]\n", "store_every = 4"),
    ("output", "timeseries", False, "[output]\n{line}\n[axes]\n", "timeseries = false"),
    ("output", "full_nominal", False, "[output]\n{line}\n[axes]\n", "full_nominal = false"),
    ("report", "title", "Fixed", _REPORT, 'title = "Fixed"'),
    ("report", "equivalence", 0.2, _REPORT, "equivalence = 0.2"),
    (
        "report",
        "within_cell",
        ("initial_angles",),
        _REPORT,
        'within_cell = ["initial_angles"]',
    ),
    ("sampling", "seed", 5, _SAMPLING, "seed = 5"),
    ("sampling", "m1", 1.5, _SAMPLING, "m1 = [1.5, 1.5]"),
    ("sampling", "q2_0", -0.1, _SAMPLING, "q2_0 = [-0.1, -0.1]"),
    ("scenarios", "u_max", 5.0, "[[scenarios]]\n{line}\n", "u_max = 5.0"),
    ("scenarios", "plant", "rigid", "[[scenarios]]\n{line}\n", 'plant = "rigid"'),
    ("scenarios", "Ts", 0.002, "[[scenarios]]\n{line}\n", "Ts = 0.002"),
    ("scenarios", "label", "one", "[[scenarios]]\n{line}\n", 'label = "one"'),
    ("axes.measurement_noise", "q", 0.01, _NOISE, ", q = 0.01"),
    ("axes.measurement_noise", "seed", 9, _NOISE, ", seed = 9"),
]


def _study(around: str, line: str) -> StudyConfig:
    text = '[[controllers]]\nname = "lqr"\n' + around.format(line=line)
    config = parse_config(text, check_controllers=False)
    return dataclasses.replace(config, text="")


@pytest.mark.parametrize(
    ("path", "name", "default", "around", "line"),
    CHANGED_DEFAULTS,
    ids=[f"{path}.{name}" for path, name, *_ in CHANGED_DEFAULTS],
)
def test_a_changed_default_moves_the_parser_the_schema_and_the_reference(
    monkeypatch: pytest.MonkeyPatch, path: str, name: str, default: Any, around: str, line: str
) -> None:
    """For a key of each declared table: the config leaving the key out parses, after the
    declaration's default changes, as the config writing the new value does (the parser
    kept no default of its own); the schema's and the rendered reference's default is the
    new one (neither kept its text)."""
    before = _study(around, "")
    written = _study(around, line)
    assert written != before, "the sample must change the parsed config"
    old = DECLARED[path][name]
    changed = dataclasses.replace(old, default=default)
    monkeypatch.setitem(DECLARED[path], name, changed)
    assert _study(around, "") == written
    text = changed.default_text()
    assert text != old.default_text()
    assert {k.name: k for k in schema_table(path).keys}[name].default == text
    assert _reference_row(render_rst(), name, path)[1] == text


def test_every_key_of_a_declared_table_comes_from_its_declaration() -> None:
    """No schema key of a declared table is written by hand (its default, type or meaning a
    second copy): a new key of such a table must be declared (or, not a scalar, be named
    structured), or this fails."""
    for table in (*SCHEMA, *schema()):
        if table.path not in DECLARED:
            assert not any(key.declared for key in table.keys), table.path
            continue
        structured = declarations.STRUCTURED.get(table.path, ())
        hand = [k.name for k in table.keys if not k.declared and k.name not in structured]
        assert not hand, f"{table.path}: declare {hand} in study.config.declarations"
        described = {k.name: k for k in table.keys if k.declared}
        assert list(described) == list(DECLARED[table.path]), table.path
        for name, key in DECLARED[table.path].items():
            assert described[name] == declared_key(key), (table.path, name)
    assert {t.path for t in SCHEMA} >= set(DECLARED)


def test_the_metrics_words_are_compute_metrics_defaults() -> None:
    """``[metrics]`` leaves its numbers to compute_metrics (None in the run ids) and the
    layers keep the config from importing it: its reference text is held equal here."""
    from study.sim.metrics import compute_metrics

    parameters = inspect.signature(compute_metrics).parameters
    for name, key in declarations.METRICS.items():
        if isinstance(key, NumberKey):
            assert key.default is None
            assert key.absent == repr(parameters[name].default), name
    assert _parse().metrics.settle_band is None


def test_the_disturbance_defaults_are_the_models() -> None:
    """A disturbance's defaults are the model's, which applies them (the parser passes the
    keys written on, so the run ids keep what the config wrote): the declaration reads them."""
    from afsmc.signals.disturbances import DISTURBANCE_KINDS, Disturbance

    model = Disturbance()
    for name, key in declarations.DISTURBANCE.items():
        if isinstance(key, NumberKey) and key.default is not None:
            expected = getattr(model, name)
            assert key.default == (expected[0] if key.pair else expected), name
    kind = declared(declarations.DISTURBANCE, "kind", StringKey)
    assert (kind.default, kind.choices) == (model.kind, DISTURBANCE_KINDS)
    entry = _study('[axes]\ndisturbance = [{{ kind = "step", amplitude = 0.1 }}]\n', "")
    assert entry.axes is not None
    assert dict(entry.axes.disturbance[0].spec) == {"kind": "step", "amplitude": 0.1}


def test_the_reference_choices_are_the_parsers() -> None:
    key = declared(declarations.SIMULATION, "reference", StringKey)
    assert set(key.choices) == {*REFERENCES, "plant"}
    assert key.type_text() == '"paper", "exciting", "plant" or table'


def test_a_changed_bound_moves_the_parser_and_the_schema(monkeypatch: pytest.MonkeyPatch) -> None:
    changed = dataclasses.replace(declarations.SIMULATION["substeps"], maximum=4)
    monkeypatch.setitem(declarations.SIMULATION, "substeps", changed)
    with pytest.raises(
        ConfigError, match=r"simulation\.substeps: got 5, expected an integer ≥ 1 and ≤ 4"
    ):
        _parse("substeps = 5")
    assert {k.name: k for k in schema_table("simulation").keys}["substeps"].type == "int in [1, 4]"


@pytest.mark.parametrize(
    ("path", "name", "bound", "line", "message", "type_text"),
    [
        (
            "report",
            "equivalence",
            {"maximum": 0.3},
            "[axes]\n[report]\nequivalence = 0.4",
            r"report\.equivalence: got 0\.4, expected a number ≥ 0 and < 0\.3",
            "number in [0, 0.3)",
        ),
        (
            "sampling",
            "phase",
            {"maximum": math.pi},
            "[sampling]\nn = 2\nphase = [0.0, 4.0]",
            r"sampling\.phase\[1\]: got 4\.0, expected a number ≥ -6\.28319 and ≤ 3\.14159",
            "[low, high] in [−2π, π]",
        ),
        (
            "axes.measurement_noise",
            "q",
            {"minimum": 0.5},
            "[axes]\nmeasurement_noise = [{ q = 0.1 }]",
            r"axes\.measurement_noise\[0\]\.q: got 0\.1, expected a number ≥ 0\.5",
            "number ≥ 0.5",
        ),
        (
            "axes.disturbance",
            "components",
            {"maximum": 8},
            '[axes]\ndisturbance = [{ kind = "noise", amplitude = 0.1, cutoff = 5.0, '
            "components = 9 }]",
            r"axes\.disturbance\[0\]\.components: got 9, expected an integer ≥ 1 and ≤ 8",
            "int in [1, 8]",
        ),
    ],
    ids=["report.equivalence", "sampling.phase", "axes.measurement_noise.q", "disturbance"],
)
def test_a_changed_bound_of_any_table_moves_its_parser_and_schema(
    monkeypatch: pytest.MonkeyPatch,
    path: str,
    name: str,
    bound: dict[str, float],
    line: str,
    message: str,
    type_text: str,
) -> None:
    monkeypatch.setitem(DECLARED[path], name, dataclasses.replace(DECLARED[path][name], **bound))
    with pytest.raises(ConfigError, match=message):
        parse_config(f'[[controllers]]\nname = "lqr"\n{line}\n', check_controllers=False)
    assert {k.name: k for k in schema_table(path).keys}[name].type == type_text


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
    simulation = declarations.SIMULATION
    assert simulation["T"].type_text() == "number > 0"
    assert simulation["Ts"].type_text() == "number in (0, T]"
    assert simulation["substeps"].type_text().startswith("int in [1, ")
    assert simulation["Ts"].default_text() == "0.001"
    assert simulation["tail_start"].type_text() == "number in [0, T]"
    assert simulation["tail_start"].default_text() == "T/2"
    assert declarations.STUDY["seed"].type_text() == "int in [0, 2⁶³)"
    assert declarations.REPORT["equivalence"].type_text() == "number in [0, 0.5)"
    assert declarations.SAMPLING["q1_0"].type_text() == "[low, high] in (−π/2, π/2)"
    assert declarations.SAMPLING["m0"].type_text() == "[low, high] > 0"
    assert declarations.NOISE["q"].default_text() == "0"  # as the declaration writes it
    assert declarations.OUTPUT["timeseries"].default_text() == "true"


def test_a_declaration_read_as_another_kind_is_refused() -> None:
    with pytest.raises(TypeError, match="'learning': declared as BoolKey"):
        declared(declarations.METRICS, "learning", NumberKey)
    assert isinstance(declared(declarations.METRICS, "learning", BoolKey), BoolKey)
    assert all(isinstance(k, RangeKey) for k in declarations.sampling_ranges().values())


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
