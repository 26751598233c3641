"""The scenario part of a study config: ``[axes]`` (full factorial) and ``[[scenarios]]``.

=================  ===========================================================================
axis               forms accepted
=================  ===========================================================================
disturbance        list of tables: ``label`` plus the keys of ``Disturbance.from_mapping``
mass               ``{m1 = [...], m0 = [...], l = [...]}`` (product of factor lists), or a list
                   of m1 factors, or a list of tables ``{m0, m1, l}``; factors of NOMINAL
initial_angles     list of ``[q1, q2]`` (rad), or ``{q1 = [...], q2 = [...]}`` (product)
measurement_noise  list of tables ``{q, qdot, seed}`` (standard deviations, rad and rad/s)
u_max              list of saturation levels, N (``inf``: none)
track_limit        list of carriage track half-lengths, m (``inf``: an endless track)
friction           list of tables ``{label, viscous, coulomb, width, carriage_viscous,
                   carriage_coulomb}``: joint friction on the two coordinates, and friction on
                   the carriage of a plant that has one (:mod:`afsmc.hardware.friction`)
actuator           list of tables ``{label, bandwidth, rate_limit}``: a first-order actuator
                   lag (Hz) with a rate limit (input unit/s; ``inf``: none),
                   :mod:`afsmc.hardware.actuator`
sensor             list of tables ``{label, delay, counts, rate, rate_cutoff}``: measurement
                   delay (s), encoder counts per revolution, measured or estimated rates and
                   the estimate's cut-off (Hz), :mod:`afsmc.hardware.sensor`
Ts                 list of controller sample periods, s
plant              list of true-plant models: ``"paper"`` (the paper's §6 equations) and/or
                   ``"rigid"`` (a uniform thin rigid rod, :mod:`afsmc.rigid_plant`)
=================  ===========================================================================

Any list of numbers may also be written ``{start, stop, num}``. A missing axis has one value,
the nominal one (no disturbance, factors 1, q(0) = (0.2, 0.2), no noise, no saturation, an
endless track, no friction, the ideal actuator and sensor, the ``[simulation]`` Ts, the
paper's plant). Seeds left out of noise tables are derived from ``[study] seed`` and the
entry's content, so they do not depend on the order of entries.
"""

from __future__ import annotations

import difflib
import hashlib
import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, TypeVar

from afsmc.hardware.actuator import ACTUATOR_KEYS, IDEAL_ACTUATOR, Actuator, ActuatorError
from afsmc.hardware.friction import FRICTION_KEYS, NO_FRICTION, Friction, FrictionError
from afsmc.hardware.sensor import IDEAL_SENSOR, SENSOR_KEYS, Sensor, SensorError
from afsmc.plants.contract import Plant
from afsmc.plants.registry import available_plants
from afsmc.signals.disturbances import Disturbance
from study.config.declarations import DISTURBANCE, NOISE, SCENARIO, SIMULATION, declared
from study.config.keys import NumberKey, StringKey
from study.config.validation import (
    MAX_AXIS_VALUES,
    Where,
    check_label,
    check_list,
    check_number,
    check_number_list,
    check_run_length,
    check_table,
    check_unique,
)

__all__ = [
    "ACTUATOR_KEYS",
    "ANGLE_KEYS",
    "AXES_KEYS",
    "DEFAULT_PLANT",
    "DISTURBANCE_KEYS",
    "FRICTION_KEYS",
    "MASS_KEYS",
    "NOISE_KEYS",
    "NO_DISTURBANCE",
    "PAPER_ANGLES",
    "SCENARIO_KEYS",
    "SENSOR_KEYS",
    "Axes",
    "DisturbanceEntry",
    "ExplicitScenario",
    "MassEntry",
    "NoiseEntry",
    "derive_seed",
    "parse_axes",
    "parse_scenarios",
]

PAPER_ANGLES = (0.2, 0.2)
_ANGLE_LIMIT = math.pi / 2
AXES_KEYS = (
    "plant",
    "disturbance",
    "mass",
    "initial_angles",
    "measurement_noise",
    "u_max",
    "track_limit",
    "friction",
    "actuator",
    "sensor",
    "Ts",
)
SCENARIO_KEYS = (
    "label",
    "controllers",
    "plant",
    "disturbance",
    "mass",
    "initial_angles",
    "measurement_noise",
    "u_max",
    "track_limit",
    "friction",
    "actuator",
    "sensor",
    "Ts",
)
DISTURBANCE_KEYS = ("label", *Disturbance.FIELDS)
MASS_KEYS = ("m0", "m1", "l")
"""The pendulum's mass keys; a plant's other parameters are keys too (:class:`MassEntry`)."""
ANGLE_KEYS = ("q1", "q2")
NOISE_KEYS = tuple(NOISE)
DEFAULT_PLANT = str(declared(SCENARIO, "plant", StringKey).default)


@dataclass(frozen=True)
class DisturbanceEntry:
    """A labelled disturbance: the mapping for :meth:`Disturbance.from_mapping`, seed resolved.

    Attributes
    ----------
    label : str
        Label in tables (unique on the axis).
    spec : tuple of (str, Any) pairs
        The keys and values of the mapping, a noise seed left out derived (default
        ``(("kind", "none"),)``: no disturbance).
    """

    label: str
    spec: tuple[tuple[str, Any], ...] = (("kind", "none"),)

    @property
    def disturbance(self) -> Disturbance:
        """The :class:`~afsmc.signals.disturbances.Disturbance` it describes."""
        return Disturbance.from_mapping(dict(self.spec))


@dataclass(frozen=True)
class MassEntry:
    """Factors on the true plant's nominal parameters, by name: the pendulum's m0, m1 and l,
    and ``other`` for any other plant's (e.g. the arm's payload ``me``).

    Attributes
    ----------
    m0 : float
        Factor on the carriage mass m0 (default 1).
    m1 : float
        Factor on the pendulum mass m1 (default 1).
    l : float
        Factor on the pendulum length l (default 1).
    other : tuple of (str, float) pairs
        Factors on other parameters of the plant, by name (sorted by name when parsed from a
        config; default: none).
    """

    m0: float = 1.0
    m1: float = 1.0
    l: float = 1.0
    other: tuple[tuple[str, float], ...] = ()

    def factors_for(self, plant: Plant) -> dict[str, float]:
        """The factors this entry puts on ``plant``'s parameters.

        m0, m1 and l apply where the plant has a parameter of that name; a factor other than 1
        on a name the plant cannot scale is an error.

        Raises
        ------
        ValueError
            If a factor names a parameter ``plant`` does not let a study scale.
        """
        factors: dict[str, float] = {}
        for name, factor in (("m0", self.m0), ("m1", self.m1), ("l", self.l), *self.other):
            if name in plant.mismatch:
                factors[name] = factor
            elif factor != 1.0:
                raise ValueError(
                    f"mass.{name}: got {factor!r}, but plant {plant.name!r} has no parameter "
                    f"{name!r} to scale (expected one of {', '.join(plant.mismatch)})"
                )
        return factors

    @property
    def is_nominal(self) -> bool:
        """True when every factor is 1 (the plant's nominal parameters)."""
        return (self.m0, self.m1, self.l) == (1.0, 1.0, 1.0) and all(
            factor == 1.0 for _, factor in self.other
        )

    def label(self) -> str:
        """Words for the factors other than 1, e.g. ``"me ×2"`` (``"nominal"`` for none)."""
        parts = [
            f"{name} ×{factor:g}"
            for name, factor in (("m0", self.m0), ("m1", self.m1), ("l", self.l), *self.other)
            if factor != 1.0
        ]
        return ", ".join(parts) or "nominal"


@dataclass(frozen=True)
class NoiseEntry:
    """Measurement noise: standard deviations on angles and rates, and its seed.

    Attributes
    ----------
    q : float
        Standard deviation of the noise on the angles, rad (default 0).
    qdot : float
        Standard deviation of the noise on the rates, rad/s (default 0).
    seed : int
        The noise seed (default 0).
    """

    q: float = float(declared(NOISE, "q", NumberKey).fixed_default())
    qdot: float = float(declared(NOISE, "qdot", NumberKey).fixed_default())
    seed: int = 0
    """The seed (a table without one: derived from the study seed and q, qdot, or 0)."""


NO_DISTURBANCE = DisturbanceEntry("none")


@dataclass(frozen=True)
class Axes:
    """The factorial axes, each a non-empty tuple.

    Each default is the axis's one nominal value (module docstring).

    Attributes
    ----------
    disturbance : tuple of DisturbanceEntry
        Torque disturbances (default: none).
    mass : tuple of MassEntry
        Factors on the true plant's nominal parameters (default: all 1).
    initial_angles : tuple of (float, float)
        Initial angles (q1, q2), rad (default (0.2, 0.2)).
    measurement_noise : tuple of NoiseEntry
        Measurement noise (default: none).
    u_max : tuple of float
        Actuator saturation levels, the plant's input unit (N for the pendulum; default
        ``inf``: none).
    Ts : tuple of float
        Controller sample periods, s (default: the declared ``[simulation]`` Ts;
        :func:`parse_axes` puts the config's).
    plant : tuple of str
        True plants, by registered name (default ``"paper"``).
    track_limit : tuple of float
        Carriage track half-lengths, m (default ``inf``: an endless track).
    friction : tuple of Friction
        Friction conditions (default: no friction).
    actuator : tuple of Actuator
        Actuators (default: the ideal one).
    sensor : tuple of Sensor
        Sensors (default: the ideal one).
    """

    disturbance: tuple[DisturbanceEntry, ...] = (NO_DISTURBANCE,)
    mass: tuple[MassEntry, ...] = (MassEntry(),)
    initial_angles: tuple[tuple[float, float], ...] = (PAPER_ANGLES,)
    measurement_noise: tuple[NoiseEntry, ...] = (NoiseEntry(),)
    u_max: tuple[float, ...] = (float(declared(SCENARIO, "u_max", NumberKey).fixed_default()),)
    Ts: tuple[float, ...] = (float(declared(SIMULATION, "Ts", NumberKey).fixed_default()),)
    plant: tuple[str, ...] = (DEFAULT_PLANT,)
    track_limit: tuple[float, ...] = (
        float(declared(SCENARIO, "track_limit", NumberKey).fixed_default()),
    )
    friction: tuple[Friction, ...] = (NO_FRICTION,)
    actuator: tuple[Actuator, ...] = (IDEAL_ACTUATOR,)
    sensor: tuple[Sensor, ...] = (IDEAL_SENSOR,)


@dataclass(frozen=True)
class ExplicitScenario:
    """One ``[[scenarios]]`` entry; ``controllers`` None means every controller.

    Attributes
    ----------
    label : str
        Label of the scenario, unique among the scenarios.
    disturbance : DisturbanceEntry
        Its torque disturbance.
    mass : MassEntry
        Its factors on the true plant's nominal parameters.
    initial_angles : tuple of (float, float)
        Initial angles (q1, q2), rad.
    measurement_noise : NoiseEntry
        Its measurement noise.
    u_max : float
        Actuator saturation, the plant's input unit (``inf``: none).
    Ts : float
        Controller sample period, s.
    controllers : tuple of str or None
        The controller labels that run it (default None: every controller).
    plant : str
        The true plant, a registered name (default ``"paper"``).
    track_limit : float
        Carriage track half-length, m (default ``inf``: an endless track).
    friction : Friction
        Friction (default: none).
    actuator : Actuator
        The actuator (default: the ideal one).
    sensor : Sensor
        The sensor (default: the ideal one).
    """

    label: str
    disturbance: DisturbanceEntry
    mass: MassEntry
    initial_angles: tuple[float, float]
    measurement_noise: NoiseEntry
    u_max: float
    Ts: float
    controllers: tuple[str, ...] | None = None
    plant: str = DEFAULT_PLANT
    track_limit: float = float(declared(SCENARIO, "track_limit", NumberKey).fixed_default())
    friction: Friction = NO_FRICTION
    actuator: Actuator = IDEAL_ACTUATOR
    sensor: Sensor = IDEAL_SENSOR


def derive_seed(study_seed: int, tag: str) -> int:
    """A seed in [0, 2³¹) from the study seed and a content tag (order independent).

    Parameters
    ----------
    study_seed : int
        The study's seed (``[study] seed``).
    tag : str
        What the seed is for, by content (e.g. ``"disturbance:<label>"``).

    Returns
    -------
    int
        The first 32 bits of the SHA-256 of ``"<study_seed>:<tag>"``, the top bit cleared.
    """
    digest = hashlib.sha256(f"{study_seed}:{tag}".encode()).hexdigest()
    return int(digest[:8], 16) & 0x7FFFFFFF


def parse_axes(where: Where, value: Any, T: float, Ts: float, seed: int) -> Axes:
    """Validate ``[axes]``; ``T`` and ``Ts`` are the [simulation] values, ``seed`` the study's.

    Parameters
    ----------
    where : Where
        The table's location (``axes``; a tune config's ``train``, ``validation``, ``test``).
    value : Any
        The table as read from TOML.
    T : float
        The ``[simulation]`` duration, s: the largest sample period of the Ts axis.
    Ts : float
        The ``[simulation]`` sample period, s: the Ts axis when the table has none.
    seed : int
        The study seed, from which the seeds of noise left out are derived
        (:func:`derive_seed`).

    Returns
    -------
    Axes
        The validated axes; an axis left out has its nominal value.
    """
    table = check_table(where, value, AXES_KEYS)
    axes: dict[str, tuple[Any, ...]] = {"Ts": (Ts,)}
    if "disturbance" in table:
        items = check_list(where.key("disturbance"), table["disturbance"])
        axes["disturbance"] = tuple(
            _disturbance(where.key("disturbance").index(i), item, seed)
            for i, item in enumerate(items)
        )
        _unique(where.key("disturbance"), [entry.label for entry in axes["disturbance"]])
    if "mass" in table:
        axes["mass"] = _mass_axis(where.key("mass"), table["mass"])
    if "initial_angles" in table:
        axes["initial_angles"] = _angles_axis(where.key("initial_angles"), table["initial_angles"])
    if "measurement_noise" in table:
        items = check_list(where.key("measurement_noise"), table["measurement_noise"])
        axes["measurement_noise"] = tuple(
            _noise(where.key("measurement_noise").index(i), item, seed)
            for i, item in enumerate(items)
        )
    if "u_max" in table:
        axes["u_max"] = check_number_list(
            where.key("u_max"), table["u_max"], minimum=0.0, exclusive=True, allow_inf=True
        )
    if "Ts" in table:
        axes["Ts"] = check_number_list(
            where.key("Ts"), table["Ts"], minimum=0.0, exclusive=True, maximum=T
        )
        for i, value in enumerate(axes["Ts"]):
            check_run_length(where.key("Ts").index(i), T, value)
    if "plant" in table:
        items = check_list(where.key("plant"), table["plant"])
        axes["plant"] = tuple(
            _plant(where.key("plant").index(i), item) for i, item in enumerate(items)
        )
    if "track_limit" in table:
        axes["track_limit"] = check_number_list(
            where.key("track_limit"),
            table["track_limit"],
            minimum=0.0,
            exclusive=True,
            allow_inf=True,
        )
    if "friction" in table:
        items = check_list(where.key("friction"), table["friction"])
        axes["friction"] = tuple(
            _friction(where.key("friction").index(i), item) for i, item in enumerate(items)
        )
        _unique(where.key("friction"), [entry.label for entry in axes["friction"]])
    for name, parse in (("actuator", _actuator), ("sensor", _sensor)):
        if name in table:
            items = check_list(where.key(name), table[name])
            axes[name] = tuple(
                parse(where.key(name).index(i), item) for i, item in enumerate(items)
            )
            _unique(where.key(name), [entry.label for entry in axes[name]])
    for name, values in axes.items():  # a repeated value would repeat runs
        if name not in ("disturbance", "friction", "actuator", "sensor"):  # labelled: unique
            check_unique(where.key(name), values)
    return Axes(**axes)


def _plant(where: Where, value: Any) -> str:
    known = available_plants()
    if not isinstance(value, str) or value not in known:
        close = difflib.get_close_matches(str(value), known, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise where.error(value, f"a registered plant: one of {', '.join(known)}{hint}")
    return value


def parse_scenarios(
    where: Where,
    value: Any,
    labels: tuple[str, ...],
    axes: Axes | None,
    T: float,
    Ts: float,
    seed: int,
) -> tuple[ExplicitScenario, ...]:
    """Validate ``[[scenarios]]``; ``labels`` are the controller labels of the study.

    Parameters
    ----------
    where : Where
        The array's location (``scenarios``).
    value : Any
        The array of tables as read from TOML (may be empty).
    labels : tuple of str
        The controller labels of the study (a scenario's ``controllers`` names some of them).
    axes : Axes or None
        The study's parsed ``[axes]`` (None: it has none), whose disturbance, friction,
        actuator and sensor entries a scenario may name by label.
    T : float
        The ``[simulation]`` duration, s: the largest sample period of a scenario.
    Ts : float
        The ``[simulation]`` sample period, s: a scenario's when it gives none.
    seed : int
        The study seed, from which the seeds of noise left out are derived
        (:func:`derive_seed`).

    Returns
    -------
    tuple of ExplicitScenario
        One per entry, in order.
    """
    keys = SCENARIO_KEYS
    known = {entry.label: entry for entry in (axes.disturbance if axes else ())}
    frictions = {entry.label: entry for entry in (axes.friction if axes else ())}
    actuators = {entry.label: entry for entry in (axes.actuator if axes else ())}
    sensors = {entry.label: entry for entry in (axes.sensor if axes else ())}
    scenarios = []
    for i, item in enumerate(check_list(where, value, non_empty=False)):
        at = where.index(i)
        table = check_table(at, item, keys)
        label = check_label(
            at.key("label"),
            declared(SCENARIO, "label", StringKey).value(table, fallback=f"scenario-{i}"),
        )
        dist = table.get("disturbance", "none")
        if isinstance(dist, str) and dist in known:
            disturbance = known[dist]
        elif dist == "none":
            disturbance = NO_DISTURBANCE
        elif isinstance(dist, dict):
            disturbance = _disturbance(at.key("disturbance"), dist, seed)
        else:
            raise at.key("disturbance").error(
                dist,
                "a disturbance table or the label of an axes.disturbance entry "
                f"({', '.join(dict.fromkeys(['none', *known]))})",
            )
        controllers = None
        if "controllers" in table:
            items = check_list(at.key("controllers"), table["controllers"])
            for j, name in enumerate(items):
                if name not in labels:
                    raise (
                        at.key("controllers")
                        .index(j)
                        .error(name, f"a controller label: one of {', '.join(labels)}")
                    )
            check_unique(at.key("controllers"), items)  # a label runs once per scenario
            controllers = tuple(items)
        scenarios.append(
            ExplicitScenario(
                label=label,
                disturbance=disturbance,
                mass=_mass_table(at.key("mass"), table["mass"])
                if isinstance(table.get("mass"), dict)
                else MassEntry(
                    m1=check_number(
                        at.key("mass"), table.get("mass", 1.0), minimum=0.0, exclusive=True
                    )
                ),
                initial_angles=_angles(
                    at.key("initial_angles"), table.get("initial_angles", list(PAPER_ANGLES))
                ),
                measurement_noise=_noise(
                    at.key("measurement_noise"), table.get("measurement_noise", {}), seed
                ),
                u_max=declared(SCENARIO, "u_max", NumberKey).parse(at, table),
                Ts=_or(declared(SCENARIO, "Ts", NumberKey).parse(at, table, maximum=T), Ts),
                controllers=controllers,
                plant=_plant(at.key("plant"), declared(SCENARIO, "plant", StringKey).value(table)),
                track_limit=declared(SCENARIO, "track_limit", NumberKey).parse(at, table),
                friction=_scenario_friction(at.key("friction"), table.get("friction"), frictions),
                actuator=_scenario_condition(
                    at.key("actuator"), table.get("actuator"), actuators, IDEAL_ACTUATOR, _actuator
                ),
                sensor=_scenario_condition(
                    at.key("sensor"), table.get("sensor"), sensors, IDEAL_SENSOR, _sensor
                ),
            )
        )
        check_run_length(at.key("Ts"), T, scenarios[-1].Ts)
    _unique(where, [scenario.label for scenario in scenarios], key="label")
    return tuple(scenarios)


def _or(value: float | None, default: float) -> float:
    """``value``, or ``default`` for a key whose declared default is a rule (None)."""
    return default if value is None else value


def _unique(where: Where, labels: list[str], key: str = "label") -> None:
    seen: set[str] = set()
    for i, label in enumerate(labels):
        if label in seen:
            raise where.index(i).key(key).error(label, "a label not used by an earlier entry")
        seen.add(label)


def _disturbance(where: Where, value: Any, seed: int) -> DisturbanceEntry:
    table = check_table(where, value, DISTURBANCE_KEYS)
    spec = {key: item for key, item in table.items() if key != "label"}
    kind = spec.get("kind", "none")
    label = check_label(
        where.key("label"), table.get("label", kind if isinstance(kind, str) else "disturbance")
    )
    for written, key in DISTURBANCE.items():  # the keys written, by their declared rule
        if written not in spec or not isinstance(key, NumberKey):
            continue
        item = spec[written]
        if key.pair and isinstance(item, list):
            if not 1 <= len(item) <= 2:
                raise where.key(written).error(item, "a number or a list of two numbers")
            for j, number in enumerate(item):
                key.check(where.key(written).index(j), number)
        else:
            key.check(where.key(written), item)
    if kind == "noise" and "seed" not in spec:
        spec["seed"] = derive_seed(seed, f"disturbance:{label}")
    try:
        Disturbance.from_mapping(spec)
    except (TypeError, ValueError) as exc:
        field = getattr(exc, "field", None)  # a DisturbanceError names its field
        name = field if field in spec else None
        at = where.key(name) if name else where
        raise at.error(spec.get(name) if name else value, f"a valid disturbance ({exc})") from None
    return DisturbanceEntry(label, tuple(spec.items()))


def _written(table: dict[str, Any]) -> dict[str, Any]:
    """A hardware table's keys as written, but its label: the model's keyword arguments (the
    model applies its own defaults, which the reference shows, to the keys left out)."""
    return {key: item for key, item in table.items() if key != "label"}


def _friction(where: Where, value: Any) -> Friction:
    """A friction table ``{label, viscous, coulomb, width, carriage_viscous, carriage_coulomb}``
    (:class:`~afsmc.hardware.friction.Friction`).

    The label defaults to ``"none"`` without friction, else to the coefficients in words.
    """
    table = check_table(where, value, FRICTION_KEYS)
    label = check_label(where.key("label"), table["label"]) if "label" in table else None
    try:  # the keys written; the model's own defaults for the others
        friction = Friction(**_written(table), label=label, owner=where.field)
    except FrictionError as exc:
        raise where.key(exc.field).error(exc.value, exc.expected) from None
    if friction.active and friction.label == NO_FRICTION.label:
        raise where.key("label").error(
            friction.label, f"a label other than {NO_FRICTION.label!r} for nonzero friction"
        )
    return friction


def _scenario_friction(where: Where, value: Any, known: dict[str, Friction]) -> Friction:
    """A scenario's ``friction``: a table, the label of an ``axes.friction`` entry, or none."""
    if value is None:
        return NO_FRICTION
    if isinstance(value, str) and value in known:
        return known[value]
    if value == NO_FRICTION.label:
        return NO_FRICTION
    if isinstance(value, dict):
        return _friction(where, value)
    labels = ", ".join(dict.fromkeys([NO_FRICTION.label, *known]))
    raise where.error(value, f"a friction table or the label of an axes.friction entry ({labels})")


def _actuator(where: Where, value: Any) -> Actuator:
    """An actuator table ``{label, bandwidth, rate_limit}``.

    The :class:`~afsmc.hardware.actuator.Actuator` it declares.

    The label defaults to ``"ideal"`` for the ideal actuator, else to its values in words.
    """
    table = check_table(where, value, ACTUATOR_KEYS)
    label = check_label(where.key("label"), table["label"]) if "label" in table else None
    try:  # the keys written; the model's own defaults for the others
        actuator = Actuator(**_written(table), label=label, owner=where.field)
    except ActuatorError as exc:
        raise where.key(exc.field).error(exc.value, exc.expected) from None
    if actuator.active and actuator.label == IDEAL_ACTUATOR.label:
        raise where.key("label").error(
            actuator.label,
            f"a label other than {IDEAL_ACTUATOR.label!r} for an actuator with a lag or a "
            "rate limit",
        )
    return actuator


def _sensor(where: Where, value: Any) -> Sensor:
    """A sensor table ``{label, delay, counts, rate, rate_cutoff}``.

    The :class:`~afsmc.hardware.sensor.Sensor` it declares.

    The label defaults to ``"ideal"`` for the ideal sensor, else to its values in words.
    """
    table = check_table(where, value, SENSOR_KEYS)
    label = check_label(where.key("label"), table["label"]) if "label" in table else None
    try:  # the keys written; the model's own defaults for the others
        sensor = Sensor(**_written(table), label=label, owner=where.field)
    except SensorError as exc:
        raise where.key(exc.field).error(exc.value, exc.expected) from None
    if sensor.active and sensor.label == IDEAL_SENSOR.label:
        raise where.key("label").error(
            sensor.label,
            f"a label other than {IDEAL_SENSOR.label!r} for a sensor with a delay, "
            "quantisation or estimated rates",
        )
    return sensor


_Condition = TypeVar("_Condition", Actuator, Sensor)


def _scenario_condition(
    where: Where,
    value: Any,
    known: dict[str, _Condition],
    ideal: _Condition,
    parse: Callable[[Where, Any], _Condition],
) -> _Condition:
    """A scenario's ``actuator`` or ``sensor``: a table, the label of an axis entry, or none."""
    if value is None:
        return ideal
    if isinstance(value, str) and value in known:
        return known[value]
    if value == ideal.label:
        return ideal
    if isinstance(value, dict):
        return parse(where, value)
    name = where.field.rsplit(".", 1)[-1]
    labels = ", ".join(dict.fromkeys([ideal.label, *known]))
    article = "an" if name[0] in "aeiou" else "a"
    raise where.error(
        value, f"{article} {name} table or the label of an axes.{name} entry ({labels})"
    )


def _check_product(where: Where, lists: Any) -> None:
    size = math.prod(len(values) for values in lists)
    if size > MAX_AXIS_VALUES:
        raise where.error(
            size,
            f"an axis of ≤ {MAX_AXIS_VALUES:,} values",
            problem=f"got a product of {size:,} values",
        )


def _mass_keys(where: Where, value: dict[str, Any]) -> None:
    for key in value:
        if not (isinstance(key, str) and key.isidentifier()):
            raise where.key(str(key)).error(value[key], "a plant parameter's name as the key")


def _mass_entry(values: dict[str, float]) -> MassEntry:
    own = {key: values[key] for key in MASS_KEYS if key in values}
    other = tuple(sorted((k, v) for k, v in values.items() if k not in MASS_KEYS))
    return MassEntry(**own, other=other)


def _mass_axis(where: Where, value: Any) -> tuple[MassEntry, ...]:
    if isinstance(value, dict):
        _mass_keys(where, value)
        if not value:
            raise where.error(value, "a table with at least one parameter factor, e.g. m1")
        lists = {
            key: check_number_list(where.key(key), value[key], minimum=0.0, exclusive=True)
            if isinstance(value[key], (list, dict))
            else (check_number(where.key(key), value[key], minimum=0.0, exclusive=True),)
            for key in value
        }
        _check_product(where, lists.values())
        return tuple(
            _mass_entry(dict(zip(lists, combo, strict=True)))
            for combo in itertools.product(*lists.values())
        )
    items = check_list(where, value)
    return tuple(
        _mass_table(where.index(i), item)
        if isinstance(item, dict)
        else MassEntry(m1=check_number(where.index(i), item, minimum=0.0, exclusive=True))
        for i, item in enumerate(items)
    )


def _mass_table(where: Where, value: Any) -> MassEntry:
    table = check_table(where, value, None)
    _mass_keys(where, table)
    return _mass_entry(
        {
            key: check_number(where.key(key), item, minimum=0.0, exclusive=True)
            for key, item in table.items()
        }
    )


def _angles_axis(where: Where, value: Any) -> tuple[tuple[float, float], ...]:
    if isinstance(value, dict):
        table = check_table(where, value, ANGLE_KEYS, required=ANGLE_KEYS)
        bounds = {
            "minimum": -_ANGLE_LIMIT,
            "exclusive": True,
            "maximum": _ANGLE_LIMIT,
            "exclusive_max": True,
        }
        q1 = check_number_list(where.key("q1"), table["q1"], **bounds)
        q2 = check_number_list(where.key("q2"), table["q2"], **bounds)
        _check_product(where, (q1, q2))
        return tuple(itertools.product(q1, q2))
    items = check_list(where, value)
    return tuple(_angles(where.index(i), item) for i, item in enumerate(items))


def _angles(where: Where, value: Any) -> tuple[float, float]:
    if not isinstance(value, list) or len(value) != 2:
        raise where.error(value, "a pair [q1, q2] of initial angles in rad")
    q1, q2 = (
        check_number(
            where.index(j),
            item,
            minimum=-_ANGLE_LIMIT,
            exclusive=True,
            maximum=_ANGLE_LIMIT,
            exclusive_max=True,
        )
        for j, item in enumerate(value)
    )
    return q1, q2


def _noise(where: Where, value: Any, seed: int) -> NoiseEntry:
    table = check_table(where, value, NOISE_KEYS)
    q = declared(NOISE, "q", NumberKey).parse(where, table)
    qdot = declared(NOISE, "qdot", NumberKey).parse(where, table)
    noise_seed = declared(NOISE, "seed", NumberKey).parse(where, table)
    if noise_seed is None:
        noise_seed = derive_seed(seed, f"measurement_noise:{q!r}:{qdot!r}") if q or qdot else 0
    return NoiseEntry(q, qdot, noise_seed)
