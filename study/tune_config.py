"""Tune configs: which controllers, which parameters over which ranges, on which scenarios.

A tune config (``study/configs/tune.toml`` is the annotated default) has

* ``[tune]``: ``name``, ``base`` (a study config whose ``[simulation]`` and ``[metrics]`` the
  runs use), optional ``T`` and ``tail_start`` overriding the base's, ``seed``, ``trials`` (per
  controller), ``population`` (NSGA-II population size), ``budget_controller`` (the label
  whose paper-gain test TV(u) is the effort budget of the chosen point);
* ``[train]`` and ``[test]``: two ``[axes]`` tables as in study configs (the held-out test set
  must differ from the training set);
* ``[[controllers]]``: ``name``, optional ``label`` and fixed ``params`` as in study configs, and
  ``space``: ``{parameter = {low, high, log}}``, every parameter a float in [low, high].

Errors are :class:`~study.validation.ConfigError`: file, dotted field, value, expectation.
"""

from __future__ import annotations

import hashlib
import json
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from afsmc.registry import make_controller
from study.config import CONFIG_DIR, StudyConfig, load_config, resolve_config
from study.config_axes import Axes, parse_axes
from study.config_controllers import ControllerEntry, parse_controllers
from study.validation import (
    ConfigError,
    Where,
    check_bool,
    check_int,
    check_list,
    check_number,
    check_string,
    check_table,
    read_text_file,
)

__all__ = [
    "SearchDimension",
    "TuneConfig",
    "TunedController",
    "load_tune_config",
    "parse_tune_config",
]

_SECTIONS = ("tune", "train", "test", "controllers")
_TUNE_KEYS = (
    "name",
    "base",
    "T",
    "tail_start",
    "seed",
    "trials",
    "population",
    "budget_controller",
)


@dataclass(frozen=True)
class SearchDimension:
    """One tuned parameter: a float in [low, high], sampled on a log scale if ``log``."""

    name: str
    low: float
    high: float
    log: bool = False


@dataclass(frozen=True)
class TunedController:
    """A controller of the tune config: its study entry and its search space."""

    entry: ControllerEntry
    space: tuple[SearchDimension, ...]


@dataclass(frozen=True)
class TuneConfig:
    """A validated tune config (module docstring); ``fingerprint`` identifies its content.

    The fingerprint hashes everything but ``trials`` (so a budget can be extended on resume)
    and includes the base study config's SHA-256.
    """

    file: str
    text: str
    name: str
    base: StudyConfig
    seed: int
    trials: int
    population: int
    budget_controller: str
    train: Axes
    test: Axes
    controllers: tuple[TunedController, ...]
    fingerprint: str

    @property
    def sha256(self) -> str:
        """SHA-256 of the config text."""
        return hashlib.sha256(self.text.encode()).hexdigest()


def load_tune_config(source: str | Path) -> TuneConfig:
    """Read and validate a tune config (a path or a bundled name such as ``"tune-smoke"``).

    Raises
    ------
    ConfigError
        On the first problem (file, field, value and expectation in the message).
    FileNotFoundError
        If the config does not exist.
    """
    path = resolve_config(source)
    return parse_tune_config(read_text_file(path), file=str(path))


def parse_tune_config(text: str, *, file: str = "<tune config>") -> TuneConfig:
    """Validate tune config ``text``; ``file`` names it in error messages."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(file, "TOML syntax", "", "valid TOML", problem=str(exc)) from None
    top = Where(file, "")
    check_table(top, data, _SECTIONS, required=_SECTIONS)
    at = top.key("tune")
    tune = check_table(at, data["tune"], _TUNE_KEYS, required=("base",))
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
    base = _override_simulation(at, tune, base)
    seed = check_int(at.key("seed"), tune.get("seed", base.seed), minimum=0)
    trials = check_int(at.key("trials"), tune.get("trials", 32), minimum=1)
    population = check_int(at.key("population"), tune.get("population", 8), minimum=2)
    sim = base.simulation
    train = parse_axes(top.key("train"), data["train"], sim.T, sim.Ts, seed)
    test = parse_axes(top.key("test"), data["test"], sim.T, sim.Ts, seed)
    if train == test:
        raise top.key("test").error(data["test"], "held-out scenarios different from [train]")
    controllers = _controllers(top.key("controllers"), data["controllers"])
    labels = [c.entry.label for c in controllers]
    budget = check_string(at.key("budget_controller"), tune.get("budget_controller", labels[0]))
    if budget not in labels:
        raise at.key("budget_controller").error(budget, f"one of the labels {', '.join(labels)}")
    content = {key: value for key, value in data.items() if key != "tune"}
    content["tune"] = {key: value for key, value in tune.items() if key != "trials"}
    content["base_sha256"] = base.sha256
    fingerprint = hashlib.sha256(
        json.dumps(content, sort_keys=True, default=str).encode()
    ).hexdigest()
    return TuneConfig(
        file=file,
        text=text,
        name=name,
        base=base,
        seed=seed,
        trials=trials,
        population=population,
        budget_controller=budget,
        train=train,
        test=test,
        controllers=controllers,
        fingerprint=fingerprint,
    )


def _override_simulation(at: Where, tune: dict[str, Any], base: StudyConfig) -> StudyConfig:
    import dataclasses

    sim = base.simulation
    T = check_number(at.key("T"), tune.get("T", sim.T), minimum=sim.Ts, exclusive=True)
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
        table = check_table(
            where.index(i), item, ("label", "name", "params", "space"), required=("name", "space")
        )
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
    table = check_table(where, spec, ("low", "high", "log"), required=("low", "high"))
    log = check_bool(where.key("log"), table.get("log", False))
    low = check_number(where.key("low"), table["low"], minimum=0.0 if log else None, exclusive=log)
    high = check_number(where.key("high"), table["high"], minimum=low, exclusive=True)
    return SearchDimension(name, low, high, log)
