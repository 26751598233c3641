"""Tune configs: which controllers, which parameters over which ranges, on which scenarios.

A tune config (``study/configs/tune.toml`` is the annotated default; every key is listed by
:data:`study.tune.schema.TUNE_SCHEMA`) has

* ``[tune]``: ``name``, ``base`` (a study config whose ``[simulation]`` and ``[metrics]`` the
  runs use), optional ``T`` and ``tail_start`` overriding the base's, ``seeds`` (the tuning
  seeds: each controller is tuned once per seed, every controller with the same seeds),
  ``trials_per_dimension`` (a controller's trial budget is this times its number of searched
  parameters), ``population`` (NSGA-II population size), ``budget_controller`` (the label
  whose paper-gain *validation* TV(u) is the effort cap of the chosen point);
* ``[train]``, ``[validation]`` and ``[test]``: three ``[axes]`` tables as in study configs,
  with no scenario in two of them (:func:`check_disjoint`): the optimiser minimises on
  ``[train]``, the rule that picks one point per controller reads ``[validation]`` only, and
  ``[test]`` is evaluated and reported, never used to choose;
* ``[[controllers]]``: ``name``, optional ``label`` and fixed ``params`` as in study configs, and
  ``space``: ``{parameter = {low, high, log}}``, every parameter a float in [low, high].

Noise seeds left out of the scenario tables are derived from the base study's seed, so the
three scenario sets do not depend on the tuning seeds.

Errors are :class:`~study.config.validation.ConfigError`: file, dotted field, value, expectation.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from afsmc.registry import make_controller
from study.config.axes import Axes, parse_axes
from study.config.controllers import ControllerEntry, parse_controllers
from study.config.study_config import CONFIG_DIR, StudyConfig, load_config, resolve_config
from study.config.validation import (
    MAX_RK4_STEPS,
    MAX_SAMPLES,
    MAX_TUNE_SEED,
    ConfigError,
    Where,
    check_bool,
    check_int,
    check_list,
    check_number,
    check_string,
    check_table,
    check_unique,
    parse_toml,
    read_text_file,
)
from study.design.scenarios import Scenario, expand_runs

__all__ = [
    "CONTROLLER_KEYS",
    "DIMENSION_KEYS",
    "MAX_TRIALS_PER_DIMENSION",
    "SCENARIO_SETS",
    "SECTIONS",
    "TUNE_KEYS",
    "SearchDimension",
    "TuneConfig",
    "TunedController",
    "check_disjoint",
    "describe_scenario",
    "load_tune_config",
    "parse_tune_config",
    "scenario_set",
]

SCENARIO_SETS = ("train", "validation", "test")
"""The three scenario sets, in the order their roles come: optimise, choose, report."""
SECTIONS = ("tune", *SCENARIO_SETS, "controllers")
"""The top-level tables of a tune config, all required."""
TUNE_KEYS = (
    "name",
    "base",
    "T",
    "tail_start",
    "seeds",
    "trials_per_dimension",
    "population",
    "budget_controller",
)
"""The keys of ``[tune]``."""
CONTROLLER_KEYS = ("label", "name", "params", "space")
"""The keys of a ``[[controllers]]`` entry."""
DIMENSION_KEYS = ("low", "high", "log")
"""The keys of one ``space`` parameter."""
MAX_TRIALS_PER_DIMENSION = 10_000
"""Most trials per searched parameter (bundled ``tune``: 16), also of ``--trials-per-dimension``."""

_RENAMED = {
    "seed": "seeds = [...], a list of tuning seeds",
    "trials": "trials_per_dimension = N, the trials per searched parameter",
}
"""Keys of earlier tune configs → what replaced them."""

_FINGERPRINT_FREE = ("trials_per_dimension", "seeds")
"""``[tune]`` keys left out of the fingerprint: a resume may extend the budget or add seeds."""


@dataclass(frozen=True)
class SearchDimension:
    """One tuned parameter: a float in [low, high], sampled on a log scale if ``log``.

    Attributes
    ----------
    name : str
        The controller parameter.
    low : float
        Lower end of the range (> 0 on a log scale).
    high : float
        Upper end of the range (> low).
    log : bool
        Sample on a log scale (default False).
    """

    name: str
    low: float
    high: float
    log: bool = False

    @property
    def centre(self) -> float:
        """The middle of the range (geometric on a log scale)."""
        return math.sqrt(self.low * self.high) if self.log else 0.5 * (self.low + self.high)


@dataclass(frozen=True)
class TunedController:
    """A controller of the tune config: its study entry and its search space.

    Attributes
    ----------
    entry : ControllerEntry
        Its study entry: label, registered name and fixed params.
    space : tuple of SearchDimension
        The searched parameters, in the order of its ``space`` table.
    """

    entry: ControllerEntry
    space: tuple[SearchDimension, ...]


@dataclass(frozen=True)
class TuneConfig:
    """A validated tune config (module docstring); ``fingerprint`` identifies its content.

    The fingerprint hashes everything but ``trials_per_dimension`` and ``seeds`` (so a budget
    can be extended, or a seed added, on resume: every (controller, seed) is its own study)
    and includes the base study config's SHA-256.

    Attributes
    ----------
    file : str
        The config's file name, as named in errors.
    text : str
        The config's text (its SHA-256 is :attr:`sha256`).
    name : str
        Name of the tuning (default: the file's stem).
    base : StudyConfig
        The base study config, its ``[simulation]`` T and tail_start overridden by
        ``[tune]``'s and no time series stored.
    seeds : tuple of int
        The tuning seeds.
    trials_per_dimension : int
        Trials per searched parameter (default 16).
    population : int
        NSGA-II population size (default 8).
    budget_controller : str
        The label whose paper-gain validation TV(u) is the effort cap of the chosen point
        (default: the first controller's).
    train : Axes
        The scenarios the optimiser minimises on.
    validation : Axes
        The scenarios the rule that picks one point per controller reads.
    test : Axes
        The scenarios evaluated and reported, never used to choose.
    controllers : tuple of TunedController
        The tuned controllers, in config order.
    fingerprint : str
        SHA-256 (hex) of the content, as above.
    """

    file: str
    text: str
    name: str
    base: StudyConfig
    seeds: tuple[int, ...]
    trials_per_dimension: int
    population: int
    budget_controller: str
    train: Axes
    validation: Axes
    test: Axes
    controllers: tuple[TunedController, ...]
    fingerprint: str

    @property
    def sha256(self) -> str:
        """SHA-256 of the config text."""
        return hashlib.sha256(self.text.encode()).hexdigest()

    def axes(self, name: str) -> Axes:
        """The scenario set ``name`` (one of :data:`SCENARIO_SETS`)."""
        if name not in SCENARIO_SETS:
            raise ValueError(f"scenario set: got {name!r}, expected one of {SCENARIO_SETS}")
        axes: Axes = getattr(self, name)
        return axes

    def trials(self, controller: TunedController, per_dimension: int | None = None) -> int:
        """The trial budget of ``controller``: trials per dimension × its dimensions."""
        n = self.trials_per_dimension if per_dimension is None else per_dimension
        return n * len(controller.space)


def load_tune_config(source: str | Path) -> TuneConfig:
    """Read and validate a tune config (a path or a bundled name such as ``"tune-smoke"``).

    Parameters
    ----------
    source : str or Path
        A file, or the name of a bundled config (``tune``, ``tune-smoke``).

    Returns
    -------
    TuneConfig
        The validated config.

    Raises
    ------
    ConfigError
        On the first problem (file, field, value and expectation in the message).
    FileNotFoundError
        If the config does not exist.
    """
    path = resolve_config(source, kind="tune")
    return parse_tune_config(read_text_file(path), file=str(path))


def parse_tune_config(text: str, *, file: str = "<tune config>") -> TuneConfig:
    """Validate tune config ``text``.

    Parameters
    ----------
    text : str
        The TOML text.
    file : str
        Names the config in error messages.

    Returns
    -------
    TuneConfig
        The validated config.

    Raises
    ------
    ConfigError
        On the first problem, e.g. a scenario in two of the three scenario sets.
    """
    try:
        data = parse_toml(text, file)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(file, "TOML syntax", "", "valid TOML", problem=str(exc)) from None
    top = Where(file, "")
    check_table(top, data, SECTIONS, required=SECTIONS)
    at = top.key("tune")
    if isinstance(data["tune"], dict):
        for old, new in _RENAMED.items():
            if old in data["tune"]:
                raise at.key(old).error(data["tune"][old], f"{new} (the key {old!r} was replaced)")
    tune = check_table(at, data["tune"], TUNE_KEYS, required=("base", "seeds"))
    name = check_string(at.key("name"), tune.get("name", Path(file).stem or "tune"))
    base_name = check_string(at.key("base"), tune["base"])
    try:
        base = load_config(
            base_name
            if Path(base_name).is_absolute() or (CONFIG_DIR / f"{base_name}.toml").is_file()
            else Path(file).parent / base_name
        )
    except FileNotFoundError as exc:
        raise at.key("base").error(base_name, f"a study config ({exc})") from None
    except ConfigError as exc:
        if "." in exc.field or "[" in exc.field:
            raise  # a study config with a bad field: its own error names it
        # not TOML, not UTF-8, or not a study config's top level: name it, echo nothing of it
        raise at.key("base").error(
            base_name,
            "a study config (bundled name or path)",
            problem=f"{exc.file} is not a valid study config",
        ) from None
    base = _override_simulation(at, tune, base)
    seeds_at = at.key("seeds")
    seeds = tuple(
        check_int(seeds_at.index(i), seed, minimum=0, maximum=MAX_TUNE_SEED)
        for i, seed in enumerate(check_list(seeds_at, tune["seeds"]))
    )
    check_unique(seeds_at, seeds)
    per_dimension = check_int(
        at.key("trials_per_dimension"),
        tune.get("trials_per_dimension", 16),
        minimum=1,
        maximum=MAX_TRIALS_PER_DIMENSION,
    )
    population = check_int(at.key("population"), tune.get("population", 8), minimum=2)
    sim = base.simulation
    sets = {
        key: parse_axes(top.key(key), data[key], sim.T, sim.Ts, base.seed) for key in SCENARIO_SETS
    }
    controllers = _controllers(top.key("controllers"), data["controllers"])
    check_disjoint(file, base, controllers[0].entry, sets)
    labels = [c.entry.label for c in controllers]
    budget = check_string(at.key("budget_controller"), tune.get("budget_controller", labels[0]))
    if budget not in labels:
        raise at.key("budget_controller").error(budget, f"one of the labels {', '.join(labels)}")
    content = {key: value for key, value in data.items() if key != "tune"}
    content["tune"] = {key: value for key, value in tune.items() if key not in _FINGERPRINT_FREE}
    content["base_sha256"] = base.sha256
    fingerprint = hashlib.sha256(
        json.dumps(content, sort_keys=True, default=str).encode()
    ).hexdigest()
    return TuneConfig(
        file=file,
        text=text,
        name=name,
        base=base,
        seeds=seeds,
        trials_per_dimension=per_dimension,
        population=population,
        budget_controller=budget,
        train=sets["train"],
        validation=sets["validation"],
        test=sets["test"],
        controllers=controllers,
        fingerprint=fingerprint,
    )


def scenario_set(base: StudyConfig, entry: ControllerEntry, axes: Axes) -> list[Scenario]:
    """The scenarios of ``axes`` run with ``base``'s settings, in run order.

    Parameters
    ----------
    base : StudyConfig
        The base study (its simulation settings).
    entry : ControllerEntry
        Any controller entry (the scenarios do not depend on it).
    axes : Axes
        A scenario set of the tune config.

    Returns
    -------
    list of Scenario
        One per run of the full factorial.
    """
    study = dataclasses.replace(base, controllers=(entry,), axes=axes, scenarios=())
    return [spec.scenario for spec in expand_runs(study)]


def describe_scenario(scenario: Scenario) -> str:
    """A scenario in words: disturbance, masses, initial angles and any non-default setting.

    Parameters
    ----------
    scenario : Scenario
        The scenario.

    Returns
    -------
    str
        Its settings, comma-separated, ending with its Ts and plant.
    """
    mass = scenario.mass
    parts = [
        f"disturbance {scenario.disturbance.label!r}",
        f"mass factors (m0, m1, l) = ({mass.m0:g}, {mass.m1:g}, {mass.l:g})",
        f"q(0) = ({scenario.q0[0]:g}, {scenario.q0[1]:g})",
    ]
    if scenario.noise.q or scenario.noise.qdot:
        parts.append(f"noise ({scenario.noise.q:g}, {scenario.noise.qdot:g})")
    if not math.isinf(scenario.u_max):
        parts.append(f"u_max {scenario.u_max:g}")
    if not math.isinf(scenario.track_limit):
        parts.append(f"track {scenario.track_limit:g}")
    if scenario.friction.active:
        parts.append(f"friction {scenario.friction.label!r} ({scenario.friction.describe()})")
    if scenario.actuator.active:
        parts.append(f"actuator {scenario.actuator.label!r} ({scenario.actuator.describe()})")
    if scenario.sensor.active:
        parts.append(f"sensor {scenario.sensor.label!r} ({scenario.sensor.describe()})")
    parts += [f"Ts {scenario.Ts:g}", f"plant {scenario.plant!r}"]
    return ", ".join(parts)


def _identity(scenario: Scenario) -> tuple[Any, ...]:
    """What makes two scenarios the same run: everything but the labels."""
    return (
        json.dumps(dict(scenario.disturbance.spec), sort_keys=True, default=str),
        scenario.mass,
        scenario.q0,
        (scenario.noise.q, scenario.noise.qdot, scenario.noise.seed),
        scenario.u_max,
        scenario.Ts,
        scenario.plant,
        scenario.track_limit,
        (
            scenario.friction.viscous,
            scenario.friction.coulomb,
            scenario.friction.width,
            scenario.friction.carriage_viscous,
            scenario.friction.carriage_coulomb,
        ),
        (scenario.actuator.bandwidth, scenario.actuator.rate_limit),
        tuple(v for k, v in scenario.sensor.spec().items() if k != "label"),
    )


def check_disjoint(
    file: str, base: StudyConfig, entry: ControllerEntry, sets: dict[str, Axes]
) -> None:
    """No scenario is in two of the scenario sets (a disturbance is compared by content).

    Parameters
    ----------
    file : str
        The tune config (named in the error).
    base : StudyConfig
        The base study (its simulation settings).
    entry : ControllerEntry
        Any controller entry of the config.
    sets : dict
        Set name (``train``, ``validation``, ``test``) → its scenario axes.

    Raises
    ------
    ConfigError
        At the later of the two sets, naming both sets and the shared scenario.
    """
    seen: dict[tuple[Any, ...], str] = {}
    for name, axes in sets.items():
        for scenario in scenario_set(base, entry, axes):
            key = _identity(scenario)
            other = seen.get(key)
            if other is not None and other != name:
                raise Where(file, name).error(
                    describe_scenario(scenario),
                    f"scenarios not in [{other}]: train, validation and test are disjoint",
                    problem=f"[{other}] and [{name}] share the scenario "
                    f"{describe_scenario(scenario)}",
                )
            seen.setdefault(key, name)


def _override_simulation(at: Where, tune: dict[str, Any], base: StudyConfig) -> StudyConfig:
    sim = base.simulation
    T = check_number(at.key("T"), tune.get("T", sim.T), minimum=sim.Ts, exclusive=True)
    samples = T / sim.Ts  # within the limits of a study config's run
    if samples > MAX_SAMPLES or samples * sim.substeps > MAX_RK4_STEPS:
        raise at.key("T").error(
            T,
            f"a duration giving ≤ {MAX_SAMPLES:,} samples and ≤ {MAX_RK4_STEPS:,} RK4 steps per "
            f"run (T / Ts = {samples:.3g} with the base's Ts = {sim.Ts:g}, "
            f"substeps = {sim.substeps})",
        )
    tail = tune.get(
        "tail_start", sim.tail_start if sim.tail_start is None or sim.tail_start < T else None
    )
    tail_start = (
        None if tail is None else check_number(at.key("tail_start"), tail, minimum=0.0, maximum=T)
    )
    simulation = dataclasses.replace(sim, T=T, tail_start=tail_start)
    output = dataclasses.replace(base.output, timeseries=False)
    return dataclasses.replace(base, simulation=simulation, output=output)


def _controllers(where: Where, value: Any) -> tuple[TunedController, ...]:
    items = check_list(where, value)
    stripped = []
    for i, item in enumerate(items):
        table = check_table(where.index(i), item, CONTROLLER_KEYS, required=("name", "space"))
        stripped.append({key: item for key, item in table.items() if key != "space"})
    entries = parse_controllers(where, stripped, True)
    out = []
    for i, (item, entry) in enumerate(zip(items, entries, strict=True)):
        at = where.index(i).key("space")
        space = check_table(at, item["space"], allowed=None)
        if not space:
            raise at.error(space, "a table of parameters, e.g. {K = {low = 1, high = 100}}")
        dims = tuple(_dimension(at.key(key), key, spec) for key, spec in space.items())
        for dim in dims:
            if dim.name in entry.params:
                raise at.key(dim.name).error(dim.name, "a parameter not fixed in params")
            for probe in (dim.low, dim.high):
                try:
                    make_controller(entry.name, **{**entry.params, dim.name: probe})
                except (TypeError, ValueError) as exc:
                    raise at.key(dim.name).error(
                        probe,
                        f"a parameter and range the {entry.name!r} controller accepts ({exc})",
                    ) from None
        out.append(TunedController(entry, dims))
    return tuple(out)


def _dimension(where: Where, name: str, spec: Any) -> SearchDimension:
    table = check_table(where, spec, DIMENSION_KEYS, required=("low", "high"))
    log = check_bool(where.key("log"), table.get("log", False))
    low = check_number(where.key("low"), table["low"], minimum=0.0 if log else None, exclusive=log)
    high = check_number(where.key("high"), table["high"], minimum=low, exclusive=True)
    return SearchDimension(name, low, high, log)
