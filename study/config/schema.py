"""Every table and key of a study config, with its type, default and meaning, declared once.

The parsers (:mod:`study.config.study_config`, :mod:`study.config.axes`,
:mod:`study.config.controllers`) validate; this module describes. A table of
:data:`~study.config.declarations.DECLARED` is described from its keys' declarations (type,
bounds, default, meaning and unit, which the parser reads too); the others' keys are written
here. ``tests/test_config_schema.py`` holds the two to the same keys (each parser's key tuple
against the table here), and the documentation renders :func:`schema` with :func:`render_rst`,
so the reference cannot drift from the code.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from afsmc.hardware.actuator import IDEAL_ACTUATOR, Actuator
from afsmc.hardware.friction import NO_FRICTION, Friction
from afsmc.hardware.sensor import IDEAL_SENSOR, Sensor
from afsmc.signals.reference import MAX_MULTISINE_COMPONENTS
from study.config.axes import NO_DISTURBANCE, PAPER_ANGLES, Axes, MassEntry
from study.config.declarations import DECLARED
from study.config.keys import DeclaredKey, RangeKey

__all__ = [
    "SCHEMA",
    "ConfigKey",
    "ConfigTable",
    "declared_key",
    "render_rst",
    "schema",
    "schema_table",
]


@dataclass(frozen=True)
class ConfigKey:
    """One key: TOML name, type, default (as written in TOML, or "required") and meaning;
    ``declared`` when described from its declaration (:func:`declared_key`), not written here.

    Attributes
    ----------
    name : str
        The TOML key.
    type : str
        Its type in words (e.g. ``"number in (0, T]"``, ``"array of tables"``).
    default : str
        The default as written in TOML, or words (``"required"``, ``"derived"``, ``"none"``).
    meaning : str
        What the key does, for the reference.
    declared : bool
        True when described from its declaration (default False: written here).
    """

    name: str
    type: str
    default: str
    meaning: str
    declared: bool = False


@dataclass(frozen=True)
class ConfigTable:
    """One table of the config: its dotted path, form, meaning and keys.

    Attributes
    ----------
    path : str
        The dotted path (``"simulation"``, ``"axes.friction"``; ``"(top level)"`` for the
        file's own keys).
    form : str
        ``"file"``, ``"table"`` or ``"array of tables"``.
    meaning : str
        A paragraph for the reference.
    keys : tuple of ConfigKey
        Its keys, in the order of the reference.
    """

    path: str
    form: str
    meaning: str
    keys: tuple[ConfigKey, ...]

    @property
    def key_names(self) -> tuple[str, ...]:
        """The names of its keys, in declaration order."""
        return tuple(key.name for key in self.keys)


def declared_key(key: DeclaredKey) -> ConfigKey:
    """The schema entry of a key declared in :mod:`study.config.declarations`: its type and
    bounds, default and meaning (with its unit) from the one declaration.

    Parameters
    ----------
    key : NumberKey, BoolKey, StringKey, ListKey or RangeKey
        The declaration.

    Returns
    -------
    ConfigKey
        Its entry, ``declared`` True (a range's meaning: ``"Range of the <meaning, unit>."``).
    """
    if isinstance(key, RangeKey):
        meaning = f"Range of the {key.described}."
    else:
        meaning = key.meaning if not key.unit else f"{key.meaning.rstrip('.')}, {key.unit}."
    return ConfigKey(key.name, key.type_text(), key.default_text(), meaning, declared=True)


def _key(path: str, name: str) -> ConfigKey:
    """The schema entry of key ``name`` of the declared table ``path``, as declared now."""
    return declared_key(DECLARED[path][name])


def _declared(path: str, form: str, meaning: str) -> ConfigTable:
    """A table whose every key is declared (:data:`~study.config.declarations.DECLARED`),
    described from the declarations as they are now."""
    return ConfigTable(path, form, meaning, tuple(map(declared_key, DECLARED[path].values())))


def _model(value: object) -> str:
    """A default a model applies (a hardware condition's), as TOML writes it: ``0``, ``0.01``,
    ``inf``, ``"measured"``; a pair of equal numbers as one."""
    if isinstance(value, tuple) and len(set(value)) == 1:
        value = value[0]
    if isinstance(value, list):
        return "[" + ", ".join(map(_model, value)) + "]"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, float):
        return "inf" if value == math.inf else f"{value:g}"
    return str(value)


def _entries(conditions: tuple[Friction, ...] | tuple[Actuator, ...] | tuple[Sensor, ...]) -> str:
    """The nominal entries of a hardware axis in TOML: ``[{ label = "none" }]``."""
    return "[" + ", ".join(f'{{ label = "{c.label}" }}' for c in conditions) + "]"


_NOMINAL = Axes()
"""The axes of a study whose ``[axes]`` table leaves every axis out."""
K = ConfigKey
_NUMBERS = "list of numbers, or {start, stop, num}"

SCHEMA: tuple[ConfigTable, ...] = (
    ConfigTable(
        "(top level)",
        "file",
        "The sections of a study config; ``[[controllers]]`` and "
        "one of ``[axes]`` or ``[[scenarios]]`` are required.",
        (
            K("study", "table", "{}", "Name, description and seed of the study."),
            K("controllers", "array of tables", "required", "The controllers compared."),
            K("simulation", "table", "{}", "Duration, sample time, integration, reference."),
            K("metrics", "table", "{}", "Options of the metrics computed for every run."),
            K("axes", "table", "none", "Full-factorial scenario axes."),
            K("scenarios", "array of tables", "[]", "Explicit extra scenarios."),
            K("sampling", "table", "none", "Monte Carlo: seeded Latin-hypercube scenarios."),
            K("output", "table", "{}", "What is stored of each run."),
            K("report", "table", "{}", "Title, reference controller and statistics of the report."),
        ),
    ),
    _declared("study", "table", "The study as a whole."),
    ConfigTable(
        "controllers",
        "array of tables",
        "One entry per controller (or, with ``sweep``, per point of a parameter grid).",
        (
            K(
                "name",
                "string",
                "required",
                "A registered controller (built-in or plugin; see "
                "``afsmc.available_controllers()``).",
            ),
            K(
                "label",
                "string",
                "the name",
                "Label in tables and figures, unique in the study; "
                'with ``sweep``, a template such as ``"afsmc a={adaptation_scale:g}"``.',
            ),
            K(
                "params",
                "table",
                "{}",
                "Keyword overrides of the controller's factory; each "
                "controller is built once at validation, so a bad value is reported here.",
            ),
            K(
                "sweep",
                "table of lists",
                "none",
                "Parameter lists whose product expands the entry "
                "into one controller per combination.",
            ),
            K(
                "family",
                "string",
                "the label as written",
                "The family the entry's controllers form: one line of the "
                "robustness–effort frontier in the report (a swept entry's label "
                "template is the default).",
            ),
        ),
    ),
    _declared("simulation", "table", "The sampled-data loop of every run."),
    ConfigTable(
        "simulation.reference",
        "table",
        "A sinusoidal reference q_d,i = offset_i + "
        "amplitude_i sin(omega_i t + phase_i), each key a pair of numbers; a key left out keeps "
        "the paper's value. Or a multisine q_d,i = offset_i + Σ_k amplitude_ik sin(omega_ik t + "
        "phase_ik) when amplitude, omega or phase is a pair of lists (one list per angle, 1 to "
        f"{MAX_MULTISINE_COMPONENTS} numbers, the angles may differ in length): amplitude and "
        "omega are then required, phase (lists as long as amplitude's) defaults to zeros, "
        "offset to [0, 0], and abs(offset_i) + Σ_k abs(amplitude_ik) must stay below π/2 (the "
        "pendulum's range: beyond π/2 it counts as fallen).",
        (
            K(
                "amplitude",
                "pair of numbers, or of lists",
                "[π/15, π/10]",
                "Amplitudes, rad (a multisine: required).",
            ),
            K(
                "omega",
                "pair of numbers, or of lists",
                "[1, 1]",
                "Angular frequencies, rad/s (a multisine: required, each ≥ 0).",
            ),
            K(
                "phase",
                "pair of numbers, or of lists",
                "[0, π/2]",
                "Phases, rad (a multisine: default zeros).",
            ),
            K("offset", "pair of numbers", "[0, 0]", "Offsets, rad (a multisine: default [0, 0])."),
        ),
    ),
    _declared("metrics", "table", "Options of the per-run metrics."),
    ConfigTable(
        "axes",
        "table",
        "The full factorial: every controller runs on every "
        "combination. A missing axis has one, nominal, value.",
        (
            K(
                "disturbance",
                "array of tables",
                "no disturbance",
                "Torque disturbances on (q1, q2), see ``axes.disturbance`` below.",
            ),
            K(
                "mass",
                "table, list of numbers or list of tables",
                f"factors {_model(MassEntry().m1)}",
                "Factors of the true plant's nominal parameters, by name: the pendulum's m0, m1, l "
                "or any parameter a plant lets a study scale (the arm's payload ``me``): "
                "``{m1 = [...], ...}`` (product), a list of m1 factors, or a list of tables. A "
                "factor on a parameter the scenario's plant does not have is refused.",
            ),
            K(
                "initial_angles",
                "list of [q1, q2] or {q1, q2}",
                _model([list(angles) for angles in _NOMINAL.initial_angles]),
                "Initial angles (q1, q2), rad, each in (−π/2, π/2) (for any plant: its first two "
                "states); a table is the product of its lists.",
            ),
            K(
                "measurement_noise",
                "array of tables",
                "none",
                "Gaussian noise on the measured state, see ``axes.measurement_noise`` below.",
            ),
            K(
                "plant",
                "list of strings",
                _model(list(_NOMINAL.plant)),
                "True plants, each a registered plant: ``paper`` (the paper's model), ``rigid`` "
                "(a uniform thin rigid rod), ``arm`` (Slotine & Li's two-link arm) or a plugin's "
                "(the catalogue lists them); every controller keeps its own nominal model, and "
                "one that does not serve a plant's family is refused, naming both.",
            ),
            K(
                "u_max",
                _NUMBERS,
                _model(list(_NOMINAL.u_max)),
                "Actuator saturation levels |u_i| ≤ u_max, in the plant's input unit (N for the "
                "pendulum's forces, N m for the arm's torques; ``inf``: none).",
            ),
            K(
                "track_limit",
                _NUMBERS,
                _model(list(_NOMINAL.track_limit)),
                "Carriage track half-lengths, m; leaving the track ends the run as a failure.",
            ),
            K(
                "friction",
                "array of tables",
                _entries(_NOMINAL.friction),
                "Joint friction on the two coordinates (any plant) and carriage friction (a "
                "plant with a carriage only), see ``axes.friction`` below. Each entry is a "
                "condition: ``friction`` (its label), ``viscous1``, ``viscous2``, ``coulomb1``, "
                "``coulomb2``, ``friction_width``, ``carriage_viscous`` and "
                "``carriage_coulomb`` columns of the metrics table.",
            ),
            K(
                "actuator",
                "array of tables",
                _entries(_NOMINAL.actuator),
                "Actuators between the controller's command and the plant, see "
                "``axes.actuator`` below; any plant. Each entry is a condition: ``actuator`` "
                "(its label), ``actuator_bandwidth`` and ``actuator_rate_limit`` columns of the "
                "metrics table.",
            ),
            K(
                "sensor",
                "array of tables",
                _entries(_NOMINAL.sensor),
                "Sensors between the plant and the controller, see ``axes.sensor`` below. Each "
                "entry is a condition: ``sensor`` (its label), ``delay``, ``encoder_counts``, "
                "``rate_estimate`` and ``rate_cutoff`` columns of the metrics table (the declared "
                "cut-off also when the rates are measured).",
            ),
            K("Ts", _NUMBERS, "[simulation.Ts]", "Controller sample periods, s."),
        ),
    ),
    ConfigTable(
        "axes.friction",
        "array of tables",
        "Viscous and Coulomb friction on each coordinate, τ_f,i = −b_i q̇_i − c_i tanh(q̇_i / w), "
        "a generalised force added to the disturbance d (q̈ = f + G u + H⁻¹ (d + τ_f)) and "
        "evaluated from the true state at every RK4 stage; the tanh smooths c_i sign(q̇_i) "
        "(within 0.5 % of it for abs(q̇_i) ≥ 3 w). On a plant with a carriage (the pendulums' "
        "XY table), F_f = −b_c v − c_c tanh(v / w) on each axis's carriage speed v is added to "
        "the input force u; a plant without a carriage (e.g. ``arm``) refuses it. Also the form "
        "of a scenario's ``friction``. Units are the plant's: for the arm's joints N·m s/rad, "
        "N·m and rad/s.",
        (
            K(
                "label",
                "string",
                f'"{NO_FRICTION.label}" without friction, else the coefficients',
                "Label in tables, unique on the axis; "
                f'``"{NO_FRICTION.label}"`` only for zero friction.',
            ),
            K(
                "viscous",
                "number or pair, ≥ 0",
                _model(NO_FRICTION.viscous),
                "b_i, the plant's input unit per rate unit (N·m s/rad for joints); one number "
                "applies to both coordinates.",
            ),
            K(
                "coulomb",
                "number or pair, ≥ 0",
                _model(NO_FRICTION.coulomb),
                "c_i, the plant's input unit (N·m for joints); one number applies to both.",
            ),
            K(
                "width",
                "number > 0",
                _model(NO_FRICTION.width),
                "Smoothing velocity w of tanh(q̇ / w), the coordinates' rate unit (rad/s); "
                "for the carriage's tanh(v / w), m/s.",
            ),
            K(
                "carriage_viscous",
                "number ≥ 0",
                _model(NO_FRICTION.carriage_viscous),
                "b_c, N s/m: viscous friction on the carriage (a plant with a carriage only).",
            ),
            K(
                "carriage_coulomb",
                "number ≥ 0",
                _model(NO_FRICTION.carriage_coulomb),
                "c_c, N: Coulomb friction on the carriage (a plant with a carriage only).",
            ),
        ),
    ),
    ConfigTable(
        "axes.actuator",
        "array of tables",
        "A first-order actuator with a rate limit: the plant feels the actuator's state v, "
        "v̇ = clip((u − v) / τ, −R, R), τ = 1 / (2π f_a), the command u held between samples "
        "and v evaluated exactly at every RK4 stage, from v = 0. Without a lag and a limit "
        "(both ``inf``, TOML's float ``inf``) it is the ideal actuator. Also the form of a "
        "scenario's ``actuator``.",
        (
            K(
                "label",
                "string",
                f'"{IDEAL_ACTUATOR.label}" for the ideal actuator, else its values',
                "Label in tables, unique on the axis; "
                f'``"{IDEAL_ACTUATOR.label}"`` only for the ideal actuator.',
            ),
            K(
                "bandwidth",
                "number > 0",
                _model(IDEAL_ACTUATOR.bandwidth),
                "f_a, Hz: the lag's −3 dB frequency (inf: none).",
            ),
            K(
                "rate_limit",
                "number > 0",
                _model(IDEAL_ACTUATOR.rate_limit),
                "R, the input unit per s (N/s for the pendulum's forces, N·m/s for joints; "
                "inf: none).",
            ),
        ),
    ),
    ConfigTable(
        "axes.sensor",
        "array of tables",
        "What the controller reads at each sample: the state delayed by ``delay`` "
        "(interpolated between samples), with the scenario's measurement noise, its angles "
        "rounded to an encoder's grid 2π / ``counts``, and its rates measured or estimated by "
        "a low-pass filtered backward difference of the angles. Without a delay, an encoder "
        "and an estimate it is the ideal sensor. An encoder or a rate estimate needs a plant "
        "with one rate state per angle state; ``[metrics] learning`` needs the ideal sensor. "
        "Also the form of a scenario's ``sensor``.",
        (
            K(
                "label",
                "string",
                f'"{IDEAL_SENSOR.label}" for the ideal sensor, else its values',
                "Label in tables, unique on the axis; "
                f'``"{IDEAL_SENSOR.label}"`` only for the ideal sensor.',
            ),
            K("delay", "number in [0, 1]", _model(IDEAL_SENSOR.delay), "Measurement delay δ, s."),
            K(
                "counts",
                "int ≥ 0",
                _model(IDEAL_SENSOR.counts),
                "Encoder counts per revolution of each angle (0: none).",
            ),
            K(
                "rate",
                '"measured" or "difference"',
                _model(IDEAL_SENSOR.rate),
                "The rates: measured, or the filtered difference of the measured angles (the "
                "rate noise then is not added).",
            ),
            K(
                "rate_cutoff",
                "number > 0",
                _model(IDEAL_SENSOR.rate_cutoff),
                "f_c, Hz: cut-off of the rate estimate's first-order low-pass (inf: the raw "
                'difference); read only with ``rate = "difference"``.',
            ),
        ),
    ),
    _declared(
        "axes.disturbance",
        "array of tables",
        "One torque disturbance d(t) on "
        "(q1, q2), N·m; also the form of a scenario's ``disturbance``.",
    ),
    ConfigTable(
        "axes.mass",
        "table",
        "The product form of the mass axis (each key a factor "
        "or a list of factors of the plant's nominal parameter of that name; also a scenario's "
        "``mass`` table). The pendulum's keys are below; another plant's are its parameters "
        "(the catalogue), e.g. the arm's ``me``.",
        (
            K("m0", _NUMBERS, _model(MassEntry().m0), "Factor of the carriage mass m0 = 1 kg."),
            K("m1", _NUMBERS, _model(MassEntry().m1), "Factor of the pendulum mass m1 = 0.5 kg."),
            K("l", _NUMBERS, _model(MassEntry().l), "Factor of the pendulum length l = 0.5 m."),
        ),
    ),
    ConfigTable(
        "axes.initial_angles",
        "table",
        "The product form of the initial angles.",
        (
            K("q1", _NUMBERS, "required", "Initial q1 values, rad."),
            K("q2", _NUMBERS, "required", "Initial q2 values, rad."),
        ),
    ),
    _declared(
        "axes.measurement_noise",
        "array of tables",
        "Additive Gaussian noise on the "
        "measured state; also the form of a scenario's ``measurement_noise``.",
    ),
    ConfigTable(
        "scenarios",
        "array of tables",
        "Explicit scenarios run besides the axes; a key left out takes the nominal value.",
        (
            _key("scenarios", "label"),
            K(
                "controllers",
                "list of labels",
                "all",
                "Controller labels this scenario runs, each once.",
            ),
            K(
                "disturbance",
                "table or label",
                _model(NO_DISTURBANCE.label),
                "A disturbance table, or the label of an ``axes.disturbance`` entry.",
            ),
            K(
                "mass",
                "number or table",
                _model(MassEntry().m1),
                "An m1 factor, or a table of factors by parameter name (``{m0, m1, l}``, "
                "``{me}``).",
            ),
            K("initial_angles", "[q1, q2]", _model(list(PAPER_ANGLES)), "Initial angles, rad."),
            K("measurement_noise", "table", "{}", "A ``{q, qdot, seed}`` table."),
            _key("scenarios", "plant"),
            _key("scenarios", "u_max"),
            _key("scenarios", "track_limit"),
            K(
                "friction",
                "table or label",
                _model(NO_FRICTION.label),
                "A friction table (``axes.friction``), or the label of an ``axes.friction`` entry.",
            ),
            K(
                "actuator",
                "table or label",
                _model(IDEAL_ACTUATOR.label),
                "An actuator table (``axes.actuator``), or the label of an ``axes.actuator`` "
                "entry.",
            ),
            K(
                "sensor",
                "table or label",
                _model(IDEAL_SENSOR.label),
                "A sensor table (``axes.sensor``), or the label of an ``axes.sensor`` entry.",
            ),
            _key("scenarios", "Ts"),
        ),
    ),
    _declared(
        "sampling",
        "table",
        "Monte Carlo scenarios: ``n`` seeded Latin-hypercube draws over the ranges given, "
        "each run by every controller as an explicit scenario ``mc-0000``, ``mc-0001``, …; a "
        "dimension not named keeps its nominal value.",
    ),
    _declared("output", "table", "What is stored of each run."),
    _declared(
        "report",
        "table",
        "How the report of the study is written (it changes no run; the manifest records it).",
    ),
)
"""The tables of a study config, in the order of the reference."""


def schema() -> tuple[ConfigTable, ...]:
    """:data:`SCHEMA` with every declared key described from its declaration as it is now
    (the parser reads the same declaration).

    Returns
    -------
    tuple of ConfigTable
        Every table of a study config, in the order of the reference.
    """

    def fresh(table: ConfigTable) -> ConfigTable:
        keys = tuple(_key(table.path, key.name) if key.declared else key for key in table.keys)
        return dataclasses.replace(table, keys=keys)

    return tuple(fresh(table) if table.path in DECLARED else table for table in SCHEMA)


def schema_table(path: str) -> ConfigTable:
    """The table at dotted ``path`` (e.g. ``"simulation"``).

    Parameters
    ----------
    path : str
        The table's dotted path, as :attr:`ConfigTable.path` writes it.

    Returns
    -------
    ConfigTable
        The table as :func:`schema` describes it now.

    Raises
    ------
    KeyError
        If no table has that path.
    """
    tables = schema()
    for table in tables:
        if table.path == path:
            return table
    raise KeyError(
        f"config schema: no table {path!r}, expected one of {', '.join(t.path for t in tables)}"
    )


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def render_rst(tables: tuple[ConfigTable, ...] | None = None) -> str:
    """The reference as reStructuredText: a rubric and a list-table per table.

    Parameters
    ----------
    tables : tuple of ConfigTable, optional
        The tables to render (default: a study config's, :func:`schema`).

    Returns
    -------
    str
        The reStructuredText.
    """
    lines: list[str] = []
    for table in schema() if tables is None else tables:
        title = table.path if table.path.startswith("(") else f"[{table.path}]"
        if table.form == "array of tables":
            title = f"[[{table.path}]]"
        lines += [
            f".. rubric:: {title}",
            "",
            table.meaning,
            "",
            ".. list-table::",
            "   :header-rows: 1",
            "   :widths: 18 22 18 42",
            "",
            "   * - key",
            "     - type",
            "     - default",
            "     - meaning",
        ]
        for key in table.keys:
            lines += [
                f"   * - ``{key.name}``",
                f"     - {_cell(key.type)}",
                f"     - ``{key.default}``"
                if key.default not in ("required", "derived")
                else f"     - *{key.default}*",
                f"     - {_cell(key.meaning)}",
            ]
        lines.append("")
    return "\n".join(lines)
