"""Expand a validated config into the ordered list of runs (controller × scenario).

Order: controllers in config order (sweeps expanded in place); for each, the factorial
scenarios in the order plant × disturbance × mass × initial angles × measurement noise ×
u_max × track limit × friction × actuator × sensor × Ts (the last varying fastest), then the
explicit ``[[scenarios]]``. Each run has a ``run_id``: the first 16 hex digits of the SHA-256
of its canonical JSON spec, so the results store can resume a study whatever the order of the
config's entries. The plant model, the track limit, the friction (its carriage coefficients
only when set), the actuator and the sensor enter the spec only when they differ from their
defaults (the paper's plant, an endless track, no friction, the ideal actuator and sensor), so
the run ids of studies from before these axes existed are unchanged.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from collections.abc import Iterable
from dataclasses import dataclass, fields
from typing import Any, TypeGuard

import numpy as np

from afsmc.hardware.actuator import IDEAL_ACTUATOR, Actuator
from afsmc.hardware.friction import NO_FRICTION, Friction
from afsmc.hardware.sensor import IDEAL_SENSOR, Sensor
from afsmc.plants.contract import Plant
from afsmc.plants.registry import get_plant
from afsmc.signals.disturbances import Disturbance
from afsmc.signals.reference import Reference
from study.config.axes import (
    DEFAULT_PLANT,
    DisturbanceEntry,
    MassEntry,
    NoiseEntry,
)
from study.config.study_config import (
    ControllerEntry,
    MetricsConfig,
    StudyConfig,
    check_learning_sensor,
)
from study.config.validation import MAX_RUNS, ConfigError
from study.sim.simulator import SimulationSettings, plant_reference

__all__ = [
    "AXIS_COLUMNS",
    "MAX_RUNS",
    "PAIR_COLUMNS",
    "ROW_COLUMNS",
    "SCENARIO_COLUMNS",
    "RunSpec",
    "Scenario",
    "count_runs",
    "expand_runs",
    "factor_names",
    "pair_columns",
    "run_reference",
]

SCENARIO_COLUMNS = (
    "index",
    "run_id",
    "controller",
    "controller_name",
    "params",
    "scenario",
    "disturbance",
    "disturbance_kind",
    "m0_factor",
    "m1_factor",
    "l_factor",
    "q1_0",
    "q2_0",
    "noise_q",
    "noise_qdot",
    "noise_seed",
    "u_max",
    "Ts",
    "substeps",
    "T",
    "nominal",
    "plant",
    "track_limit",
    "friction",
    "viscous1",
    "viscous2",
    "coulomb1",
    "coulomb2",
    "friction_width",
    "carriage_viscous",
    "carriage_coulomb",
    "actuator",
    "actuator_bandwidth",
    "actuator_rate_limit",
    "sensor",
    "delay",
    "encoder_counts",
    "rate_estimate",
    "rate_cutoff",
)
"""Columns describing a run, in table order; ``param_<key>`` columns follow them."""

AXIS_COLUMNS = {
    "plant": ("plant",),
    "disturbance": ("disturbance",),
    "mass": ("m0_factor", "m1_factor", "l_factor"),
    "initial_angles": ("q1_0", "q2_0"),
    "measurement_noise": ("noise_q", "noise_qdot", "noise_seed"),
    "u_max": ("u_max",),
    "track_limit": ("track_limit",),
    "friction": (
        "friction",
        "viscous1",
        "viscous2",
        "coulomb1",
        "coulomb2",
        "friction_width",
        "carriage_viscous",
        "carriage_coulomb",
    ),
    "actuator": ("actuator", "actuator_bandwidth", "actuator_rate_limit"),
    "sensor": ("sensor", "delay", "encoder_counts", "rate_estimate", "rate_cutoff"),
    "Ts": ("Ts",),
}
"""Each scenario axis (a key of ``[axes]``) → the columns of :data:`SCENARIO_COLUMNS` that
:meth:`RunSpec.flat` writes it to, one per component of its value."""

ROW_COLUMNS = ("index", "run_id", "controller", "controller_name", "params")
"""Columns of :data:`SCENARIO_COLUMNS` that say which row and which controller, not which
scenario (never a pairing key)."""

PAIR_COLUMNS = tuple(
    column
    for column in SCENARIO_COLUMNS
    if column == "scenario" or any(column in columns for columns in AXIS_COLUMNS.values())
)
"""The scenario's identity: two runs of two controllers are a pair when they agree on every one
of these columns (and on the table's ``<parameter>_factor`` columns, :func:`pair_columns`).
Derived: ``scenario`` (the factorial ``"axes"`` or an explicit scenario's label) and every column
of every axis (:data:`AXIS_COLUMNS`), in table order, so that a new axis (the plant, the track
limit) is never left out of a pairing. The other scenario columns follow from these (``T``,
``substeps`` and ``nominal`` from the study and the axes, ``disturbance_kind`` from the
disturbance)."""

_UNDECLARED = {c for columns in AXIS_COLUMNS.values() for c in columns} - set(SCENARIO_COLUMNS)
if _UNDECLARED:  # pragma: no cover - a declaration error, caught on import
    raise RuntimeError(f"AXIS_COLUMNS names columns not in SCENARIO_COLUMNS: {_UNDECLARED}")


def pair_columns(columns: Iterable[str]) -> list[str]:
    """The pairing keys among a table's ``columns``: :data:`PAIR_COLUMNS` then ``*_factor``.

    Parameters
    ----------
    columns : iterable of str
        A metrics table's columns.

    Returns
    -------
    list of str
        The :data:`PAIR_COLUMNS` present, in their order, then every other ``<parameter>_factor``
        column (a plant's mismatch factors beyond m0, m1, l, e.g. the arm's ``me_factor``), in
        table order.
    """
    present = list(columns)
    keys = [column for column in PAIR_COLUMNS if column in present]
    return keys + [c for c in present if str(c).endswith("_factor") and c not in keys]


@dataclass(frozen=True)
class Scenario:
    """Everything about a run except the controller.

    Attributes
    ----------
    source : str
        Where it comes from: ``"axes"`` (the full factorial) or an explicit scenario's label
        (the ``scenario`` column).
    disturbance : DisturbanceEntry
        The torque disturbance.
    mass : MassEntry
        Factors on the true plant's nominal parameters.
    q0 : tuple of (float, float)
        Initial angles (q1, q2), rad (the rates start at 0).
    noise : NoiseEntry
        Measurement noise.
    u_max : float
        Actuator saturation, the plant's input unit (``inf``: none).
    Ts : float
        Controller sample period, s.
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

    source: str
    disturbance: DisturbanceEntry
    mass: MassEntry
    q0: tuple[float, float]
    noise: NoiseEntry
    u_max: float
    Ts: float
    plant: str = DEFAULT_PLANT
    track_limit: float = math.inf
    friction: Friction = NO_FRICTION
    actuator: Actuator = IDEAL_ACTUATOR
    sensor: Sensor = IDEAL_SENSOR


@dataclass(frozen=True)
class RunSpec:
    """One run of a study: plain, picklable data (no compiled objects).

    Attributes
    ----------
    index : int
        Position of the run in spec order (0, 1, …).
    run_id : str
        The first 16 hex digits of the SHA-256 of the run's canonical JSON spec.
    controller : ControllerEntry
        The controller.
    scenario : Scenario
        The scenario.
    T : float
        Duration of the run, s.
    substeps : int
        RK4 steps per sample: the study's, scaled to the scenario's Ts
        (max(1, round(substeps × Ts / base Ts))).
    reference : Reference
        The reference (:func:`run_reference`).
    tail_start : float or None
        Start of the tail window of the tail metrics, s (None: the metrics' default).
    metrics : MetricsConfig
        Options of the metrics.
    store_every : int
        The time-series decimation (1: every sample, 0: no time series).
    nominal : bool
        True for a nominal scenario (stored at full rate with ``[output] full_nominal``).
    param_keys : tuple of str
        The numeric controller parameters that get a ``param_<key>`` column in the table
        (default: none).
    factor_keys : tuple of str
        The plant parameters besides m0, m1 and l that the study scales, a ``<key>_factor``
        column each (:func:`factor_names`; default: none).
    """

    index: int
    run_id: str
    controller: ControllerEntry
    scenario: Scenario
    T: float
    substeps: int
    reference: Reference
    tail_start: float | None
    metrics: MetricsConfig
    store_every: int
    nominal: bool
    param_keys: tuple[str, ...] = ()
    factor_keys: tuple[str, ...] = ()

    def settings(self) -> SimulationSettings:
        """Simulation settings of the run."""
        noise = self.scenario.noise
        return SimulationSettings(
            T=self.T,
            Ts=self.scenario.Ts,
            substeps=self.substeps,
            u_max=self.scenario.u_max,
            noise_q=noise.q,
            noise_qdot=noise.qdot,
            noise_seed=noise.seed,
            track_limit=self.scenario.track_limit,
        )

    def plant(self) -> np.ndarray:
        """The true plant's packed parameters: its nominal ones scaled by the scenario's factors."""
        model = get_plant(self.scenario.plant)
        return model.packed(self.scenario.mass.factors_for(model))

    def disturbance(self) -> Disturbance:
        """The torque disturbance of the run."""
        return self.scenario.disturbance.disturbance

    def x0(self) -> tuple[float, float, float, float]:
        """Initial plant state (q1, q2, 0, 0)."""
        return (self.scenario.q0[0], self.scenario.q0[1], 0.0, 0.0)

    def flat(self) -> dict[str, Any]:
        """The scenario columns of the run's table row (see :data:`SCENARIO_COLUMNS`)."""
        s = self.scenario
        row: dict[str, Any] = {
            "index": self.index,
            "run_id": self.run_id,
            "controller": self.controller.label,
            "controller_name": self.controller.name,
            "params": json.dumps(self.controller.params, sort_keys=True),
            "scenario": s.source,
            "disturbance": s.disturbance.label,
            "disturbance_kind": dict(s.disturbance.spec).get("kind", "none"),
            "m0_factor": s.mass.m0,
            "m1_factor": s.mass.m1,
            "l_factor": s.mass.l,
            "q1_0": s.q0[0],
            "q2_0": s.q0[1],
            "noise_q": s.noise.q,
            "noise_qdot": s.noise.qdot,
            "noise_seed": s.noise.seed,
            "u_max": s.u_max,
            "Ts": s.Ts,
            "substeps": self.substeps,
            "T": self.T,
            "nominal": self.nominal,
            "plant": s.plant,
            "track_limit": s.track_limit,
            **s.friction.columns(),
            **s.actuator.columns(),
            **s.sensor.columns(),
        }
        other = dict(s.mass.other)
        for key in self.factor_keys:
            row[f"{key}_factor"] = float(other.get(key, 1.0))
        for key in self.param_keys:
            value = self.controller.params.get(key)
            row[f"param_{key}"] = float(value) if _is_number(value) else math.nan
        return row


def _is_number(value: Any) -> TypeGuard[int | float]:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _canonical(
    controller: ControllerEntry,
    scenario: Scenario,
    config: StudyConfig,
    substeps: int,
    store_every: int,
) -> str:
    spec: dict[str, Any] = {
        "controller": {
            "label": controller.label,
            "name": controller.name,
            "params": controller.params,
        },
        "scenario": {
            "disturbance": dict(scenario.disturbance.spec),
            "disturbance_label": scenario.disturbance.label,
            "mass": [scenario.mass.m0, scenario.mass.m1, scenario.mass.l],
            **({"mass_other": dict(scenario.mass.other)} if scenario.mass.other else {}),
            "q0": list(scenario.q0),
            "noise": [scenario.noise.q, scenario.noise.qdot, scenario.noise.seed],
            "u_max": scenario.u_max,
            "Ts": scenario.Ts,
        },
        "simulation": {
            "T": config.simulation.T,
            "substeps": substeps,
            "reference": run_reference(config, scenario).as_array().tolist(),
            "tail_start": config.simulation.tail_start,
        },
        "metrics": [
            config.metrics.settle_band,
            config.metrics.chatter_cutoff_hz,
            config.metrics.track_band,
        ],
        "store_every": store_every,
    }
    if scenario.plant != DEFAULT_PLANT:  # only when set: older run ids stay the same
        spec["scenario"]["plant"] = scenario.plant
    if not math.isinf(scenario.track_limit):
        spec["scenario"]["track_limit"] = scenario.track_limit
    if scenario.friction != NO_FRICTION:  # its carriage keys only when set (Friction.spec)
        spec["scenario"]["friction"] = scenario.friction.spec()
    if scenario.actuator.spec() != IDEAL_ACTUATOR.spec():
        spec["scenario"]["actuator"] = scenario.actuator.spec()
    if scenario.sensor.spec() != IDEAL_SENSOR.spec():
        spec["scenario"]["sensor"] = scenario.sensor.spec()
    if config.metrics.learning:  # only when set: older run ids stay the same
        spec["learning_metrics"] = True
    return json.dumps(spec, sort_keys=True, separators=(",", ":"))


def _is_nominal(scenario: Scenario, base_Ts: float) -> bool:
    spec = dict(scenario.disturbance.spec)
    amplitude = spec.get("amplitude", 0.0)
    quiet = spec.get("kind", "none") == "none" or (
        spec.get("kind") != "noise"
        and all(a == 0 for a in (amplitude if isinstance(amplitude, list) else [amplitude]))
    )
    return (
        quiet
        and scenario.mass.is_nominal
        and scenario.q0 == tuple(get_plant(scenario.plant).x0[:2])
        and scenario.noise.q == 0
        and scenario.noise.qdot == 0
        and math.isinf(scenario.u_max)
        and scenario.Ts == base_Ts
        and get_plant(scenario.plant).models_itself
        and math.isinf(scenario.track_limit)
        and not scenario.friction.active
        and not scenario.actuator.active
        and not scenario.sensor.active
    )


def _factorial(config: StudyConfig) -> list[Scenario]:
    axes = config.axes
    if axes is None:
        return []
    return [  # one product in axis order, written as two (typeshed types ≤ 10 iterables)
        Scenario("axes", d, m, q0, noise, u_max, Ts, plant, track, friction, actuator, sensor)
        for plant, d, m, q0, noise, u_max, track, friction in itertools.product(
            axes.plant,
            axes.disturbance,
            axes.mass,
            axes.initial_angles,
            axes.measurement_noise,
            axes.u_max,
            axes.track_limit,
            axes.friction,
        )
        for actuator, sensor, Ts in itertools.product(axes.actuator, axes.sensor, axes.Ts)
    ]


def expand_runs(config: StudyConfig) -> list[RunSpec]:
    """The study's runs in spec order (see the module docstring).

    Parameters
    ----------
    config : StudyConfig
        The validated config.

    Returns
    -------
    list of RunSpec
        One per (controller, scenario), in spec order (``index`` is the position).

    Raises
    ------
    ConfigError
        If two runs would be identical (an explicit scenario repeating a factorial one), or a
        scenario does not fit its plant (a factor on a parameter it lacks, a track limit or
        carriage friction without a carriage, an encoder or a rate estimate without one rate
        per angle, the learning metrics with an active sensor, a controller that does not
        serve the plant's family).
    """
    factorial = _factorial(config)
    explicit = [
        (
            Scenario(
                e.label,
                e.disturbance,
                e.mass,
                e.initial_angles,
                e.measurement_noise,
                e.u_max,
                e.Ts,
                e.plant,
                e.track_limit,
                e.friction,
                e.actuator,
                e.sensor,
            ),
            e.controllers,
        )
        for e in config.scenarios
    ]
    param_keys = tuple(
        sorted(
            {
                key
                for c in config.controllers
                for key, value in c.params.items()
                if _is_number(value)
            }
        )
    )
    every = factorial + [s for s, _ in explicit]
    factor_keys = factor_names(config)
    _check_plants(config, every)
    base = config.simulation
    runs: list[RunSpec] = []
    seen: dict[str, str] = {}
    for controller in config.controllers:
        chosen = [(s, "axes") for s in factorial] + [
            (s, f"scenarios[{j}]")
            for j, (s, only) in enumerate(explicit)
            if only is None or controller.label in only
        ]
        for scenario, origin in chosen:
            substeps = max(1, round(base.substeps * scenario.Ts / base.Ts))
            nominal = _is_nominal(scenario, base.Ts)
            store_every = (
                0
                if not config.output.timeseries
                else 1
                if nominal and config.output.full_nominal
                else config.output.store_every
            )
            text = _canonical(controller, scenario, config, substeps, store_every)
            run_id = hashlib.sha256(text.encode()).hexdigest()[:16]
            if run_id in seen:
                raise ConfigError(
                    config.file,
                    origin,
                    scenario.source,
                    f"a scenario not already run for {controller.label!r} "
                    f"(it repeats one from {seen[run_id]})",
                )
            seen[run_id] = origin
            runs.append(
                RunSpec(
                    len(runs),
                    run_id,
                    controller,
                    scenario,
                    base.T,
                    substeps,
                    run_reference(config, scenario),
                    base.tail_start,
                    config.metrics,
                    store_every,
                    nominal,
                    param_keys,
                    factor_keys,
                )
            )
    return runs


def factor_names(config: StudyConfig) -> tuple[str, ...]:
    """The plant parameters a study scales besides m0, m1 and l (sorted): each is a
    ``<name>_factor`` column of its table, after :data:`SCENARIO_COLUMNS`.

    Parameters
    ----------
    config : StudyConfig
        The validated config (its ``[axes]`` mass entries and its explicit scenarios').

    Returns
    -------
    tuple of str
        The parameter names, sorted (empty when the study scales only m0, m1 and l).
    """
    masses = list(config.axes.mass if config.axes is not None else ())
    masses += [s.mass for s in config.scenarios]
    return tuple(sorted({name for mass in masses for name, _ in mass.other}))


def run_reference(config: StudyConfig, scenario: Scenario) -> Reference:
    """The reference of a run: the study's, or its plant's when the study says ``"plant"``.

    Parameters
    ----------
    config : StudyConfig
        The study (its ``[simulation] reference``).
    scenario : Scenario
        The run's scenario (its plant).

    Returns
    -------
    Reference
        The reference the run tracks.
    """
    if config.simulation.reference is not None:
        return config.simulation.reference
    return plant_reference(get_plant(scenario.plant))


def _field(config: StudyConfig, scenario: Scenario, axis: str) -> str:
    """Where ``scenario``'s value of ``axis`` is written: ``axes.<axis>[i]`` (the entry of a
    factorial scenario) or ``scenarios[j].<axis>`` (an explicit scenario's key)."""
    if scenario.source == "axes" and config.axes is not None:
        entries = getattr(config.axes, axis)
        value = getattr(scenario, axis)
        return f"axes.{axis}[{entries.index(value)}]" if value in entries else f"axes.{axis}"
    for j, entry in enumerate(config.scenarios):
        if entry.label == scenario.source:
            return f"scenarios[{j}].{axis}"
    return axis


def _check_conditions(config: StudyConfig, scenario: Scenario, plant: Plant) -> None:
    """Carriage friction needs a carriage; an encoder or a rate estimate needs one rate state
    per angle state (:meth:`~afsmc.plants.contract.Plant.noise_channels`)."""
    friction = scenario.friction
    if friction.on_carriage and not plant.track_states:
        name = "carriage_viscous" if friction.carriage_viscous > 0 else "carriage_coulomb"
        raise ConfigError(
            config.file,
            f"{_field(config, scenario, 'friction')}.{name}",
            getattr(friction, name),
            f"0 (no carriage friction): plant {plant.name!r} has no carriage",
        )
    sensor = scenario.sensor
    if sensor.counts > 0 or sensor.estimated:
        channels = plant.noise_channels()
        angles, rates = channels.count(1), channels.count(2)
        if angles != rates:
            name = "counts" if sensor.counts > 0 else "rate"
            raise ConfigError(
                config.file,
                f"{_field(config, scenario, 'sensor')}.{name}",
                getattr(sensor, name),
                f"{'0' if name == 'counts' else repr('measured')}: plant {plant.name!r} has "
                f"{angles} angle and {rates} rate states, and an encoder or a rate estimate "
                "needs one rate state per angle state",
            )


def _check_plants(config: StudyConfig, scenarios: list[Scenario]) -> None:
    """Every scenario's factors name parameters of its plant; a track limit needs a track, and
    so does carriage friction; an encoder or a rate estimate needs a rate per angle; the
    learning metrics need the ideal sensor; every controller serves the plants it runs on."""
    check_learning_sensor(config.file, config.metrics, config.axes, config.scenarios)
    for scenario in scenarios:
        plant = get_plant(scenario.plant)
        try:
            scenario.mass.factors_for(plant)
        except ValueError as exc:
            raise ConfigError(
                config.file,
                "axes.mass",
                scenario.mass.label(),
                "factors on parameters of the scenario's plant",
                problem=str(exc),
            ) from None
        if not plant.track_states and not math.isinf(scenario.track_limit):
            raise ConfigError(
                config.file,
                "axes.track_limit",
                scenario.track_limit,
                f"an endless track (inf): plant {plant.name!r} has no track",
            )
        _check_conditions(config, scenario, plant)
    plants = [get_plant(name) for name in sorted({s.plant for s in scenarios})]
    for controller in config.controllers:
        family = controller.plant_family
        for plant in plants:
            if family is not None and family != plant.family:
                raise ConfigError(
                    config.file,
                    "controllers",
                    controller.label,
                    f"a controller that serves plant {plant.name!r} (family {plant.family!r}): "
                    f"{controller.name!r} serves the {family!r} family only",
                )


def count_runs(config: StudyConfig) -> int:
    """Number of runs of ``config``, counted without expanding the matrix.

    Parameters
    ----------
    config : StudyConfig
        The validated config.

    Returns
    -------
    int
        The controllers × (the factorial scenarios + the explicit scenarios every controller
        runs), plus the controllers listed by each explicit scenario that names some.
    """
    factorial = 0
    if config.axes is not None:
        factorial = math.prod(len(getattr(config.axes, f.name)) for f in fields(config.axes))
    per_all = factorial + sum(1 for e in config.scenarios if e.controllers is None)
    chosen = sum(len(e.controllers) for e in config.scenarios if e.controllers is not None)
    return len(config.controllers) * per_all + chosen
