"""``afsmc-study tune [CONFIG] [--out DIR] [--trials-per-dimension N]``: equal-budget tuning.

Every controller of the tune config (:mod:`study.tune.config`, default ``tune``) gets the same
optimiser, Optuna's NSGA-II (``population`` from the config; with fewer trials than the
population it is random search), the same budget per searched dimension (its trial count is
``trials_per_dimension`` × its number of searched parameters) and the same sampler seeds: one
study per (controller, seed) for each of the config's ``seeds``, its sampler seeded with that
seed and nothing else (no label), minimising two objectives on the ``[train]`` scenarios:

* tail RMS: the mean over scenarios of the metric ``rms_tail``
  (:func:`study.sim.metrics.combined_tail_rms`: √((rms_tail_q1² + rms_tail_q2²)/2)), rad;
* TV(u): the mean over scenarios of the total variation of u, N.

A failed run (fall, divergence, exception) counts as :data:`PENALTY_RMS` = 1 rad and
:data:`PENALTY_TV` = 1e7 N, worse than any run that holds. Each scenario is a run of the study
machinery (:func:`study.design.scenarios.expand_runs`, :func:`study.run.runner.execute_run`) with
the base study's simulation and metric settings. The Pareto points of every study (Pareto on the
training set) and each controller's paper-gain point (the factory defaults, ``trial = -1``, ``seed =
-1``) are then evaluated on the ``[validation]`` and the ``[test]`` scenarios.

**The choice** of one point per controller (:mod:`study.tune.choice`) reads the validation
columns only: per (controller, seed) the lowest validation tail RMS among the Pareto points
whose validation TV(u) is within the cap (the budget controller's paper-gain validation
TV(u)) and whose validation runs all hold; per controller, the seed whose choice has the
median validation tail RMS. A controller with no such point is reported as "no point within
the effort cap on validation" and not ranked. The test set is reported for every Pareto point
and for the chosen one, with the spread of the per-seed choices across seeds, and never
chooses.

Resumable: the trials live in ``DIR/tune.db`` (Optuna's SQLite storage), one study per
(controller, seed) named ``<label>-s<seed>-<fingerprint[:12]>`` with the fingerprint also in
its user attrs; a folder tuned with a different config (anything but
``trials_per_dimension`` and ``seeds``) is refused. ``MaxTrialsCallback`` stops each study at
its budget of stored trials, so a resume completes the budget instead of adding to it. A
fresh study's sampler is seeded with the tuning seed; a resumed one with a seed derived from
(seed, number of stored trials): a fresh run is reproducible bit for bit, a resumed one given
where it stopped.

Outputs in ``DIR``: ``pareto.parquet`` (every trial with ``seed`` and its training
objectives; Pareto and paper points with their validation and test objectives; the rule's
columns ``cap_tv``, ``seed_choice``, ``chosen``; its checksum recorded in ``tune.json`` and
verified by every reader, :mod:`study.tune.table`), ``tuned-summary.csv``
(:func:`study.tune.choice.tuned_summary`: per controller the chosen point, its validation and
test outcomes and the test spread across seeds) and ``tuned.toml``
(:mod:`study.tune.tuned_params`). The command is :mod:`afsmc_study.tune`.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import math
import sqlite3
from collections.abc import Mapping
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from study.config.axes import Axes, derive_seed
from study.design.scenarios import expand_runs
from study.errors import UsageError, import_extra
from study.progress import Progress
from study.run.runner import execute_run
from study.tune.choice import choose_points, tuned_summary
from study.tune.config import (
    MAX_TRIALS_PER_DIMENSION,
    SCENARIO_SETS,
    TuneConfig,
    TunedController,
)
from study.tune.table import RECORD_KEY, read_tune_meta, write_tune_meta, write_tune_table
from study.tune.tuned_params import write_tuned

__all__ = ["PENALTY_RMS", "PENALTY_TV", "SUMMARY_FILE", "evaluate", "study_name", "tune"]

PENALTY_RMS = 1.0
"""Tail RMS (rad) counted for a failed run."""
PENALTY_TV = 1e7
"""TV(u) (N) counted for a failed run."""
SUMMARY_FILE = "tuned-summary.csv"
"""Per controller: the chosen point and the spread across seeds (written next to tuned.toml)."""


def evaluate(
    config: TuneConfig, axes: Axes, controller: TunedController, params: Mapping[str, Any]
) -> dict[str, float]:
    """Objectives of ``controller`` with ``params`` (over its fixed ones) on the ``axes``.

    Parameters
    ----------
    config : TuneConfig
        The tune config (its base study's simulation and metric settings).
    axes : Axes
        One of its scenario sets.
    controller : TunedController
        The controller.
    params : Mapping
        Values of searched parameters (empty: the paper-gain point).

    Returns
    -------
    dict
        ``rms`` and ``tv`` (the objectives of the module docstring) and ``failures``.
    """
    entry = dataclasses.replace(controller.entry, params={**controller.entry.params, **params})
    study = dataclasses.replace(config.base, controllers=(entry,), axes=axes, scenarios=())
    rms, tv, failures = [], [], 0
    for spec in expand_runs(study):
        row, _ = execute_run(spec)
        value = float(row["rms_tail"])
        if not row["success"] or not math.isfinite(value) or not math.isfinite(row["u_tv"]):
            failures += 1
            rms.append(PENALTY_RMS)
            tv.append(PENALTY_TV)
        else:
            rms.append(value)
            tv.append(float(row["u_tv"]))
    return {"rms": float(np.mean(rms)), "tv": float(np.mean(tv)), "failures": float(failures)}


if TYPE_CHECKING:
    import optuna
    from optuna.storages import RDBStorage


def _optuna() -> ModuleType:
    """Optuna, an extra (``pip install 'afsmc-study[tune]'``): imported only to tune."""
    return import_extra("optuna", "tune", "afsmc-study tune")


def study_name(config: TuneConfig, controller: TunedController, seed: int) -> str:
    """The Optuna study of (``controller``, ``seed``): ``<label>-s<seed>-<fingerprint[:12]>``.

    Parameters
    ----------
    config : TuneConfig
        The tune config (its fingerprint).
    controller : TunedController
        The controller (its label).
    seed : int
        The tuning seed.

    Returns
    -------
    str
        The study's name in ``tune.db``.
    """
    return f"{controller.entry.label}-s{seed}-{config.fingerprint[:12]}"


def _study(
    config: TuneConfig, controller: TunedController, seed: int, storage: RDBStorage
) -> optuna.Study:
    api = _optuna()
    name = study_name(config, controller, seed)
    existing = api.study.get_all_study_names(storage)
    n_done = 0
    if name in existing:
        n_done = len(api.load_study(study_name=name, storage=storage).trials)
    sampler = api.samplers.NSGAIISampler(
        population_size=config.population,
        seed=seed if n_done == 0 else derive_seed(seed, f"resume:{n_done}"),
    )
    study = api.create_study(
        study_name=name,
        storage=storage,
        load_if_exists=True,
        directions=["minimize", "minimize"],
        sampler=sampler,
    )
    stored = study.user_attrs.get("fingerprint")
    if stored is None:
        study.set_user_attr("fingerprint", config.fingerprint)
        study.set_user_attr("seed", seed)
    elif stored != config.fingerprint:  # pragma: no cover - the name carries it too
        raise UsageError(
            f"{storage.url}: study {name!r} has fingerprint {stored}, expected {config.fingerprint}"
        )
    return study


def _storage(path: Path) -> RDBStorage:
    """Optuna's SQLite storage at ``path``, in write-ahead-log mode with fewer fsyncs.

    Every trial is a handful of commits; with SQLite's defaults each one waits for the disk
    (about 10 ms), which was most of a small tuning run's time. ``journal_mode = WAL`` with
    ``synchronous = NORMAL`` keeps the database consistent through a crash of the process
    (an interrupted tuning resumes as before); only a power cut can lose the last trials.
    """
    file = str(path.resolve())

    def connect() -> sqlite3.Connection:
        connection = sqlite3.connect(file, timeout=60.0)
        connection.execute("PRAGMA journal_mode = WAL")
        connection.execute("PRAGMA synchronous = NORMAL")
        return connection

    storages = import_extra("optuna.storages", "tune", "afsmc-study tune")
    return storages.RDBStorage(f"sqlite:///{file}", engine_kwargs={"creator": connect})


def _check_folder(config: TuneConfig, out: Path) -> None:
    """Refuse a folder tuned with another config; write its ``tune.json`` (keeping the
    record of a table already there, which stays valid until the new one replaces it)."""
    stored = read_tune_meta(out) or {}
    if stored and stored.get("fingerprint") != config.fingerprint:
        raise UsageError(
            f"--out {out}: tuned with another config (fingerprint "
            f"{str(stored.get('fingerprint', '?'))[:12]}, this one {config.fingerprint[:12]}); "
            "expected the same config or a new folder"
        )
    out.mkdir(parents=True, exist_ok=True)
    record = {RECORD_KEY: stored[RECORD_KEY]} if RECORD_KEY in stored else {}
    write_tune_meta(
        out,
        {
            "fingerprint": config.fingerprint,
            "config": config.file,
            "config_sha256": config.sha256,
            "config_text": config.text,
            **record,
        },
    )


def _optimise(
    config: TuneConfig,
    controller: TunedController,
    study: optuna.Study,
    trials: int,
    bar: Progress,
) -> None:
    api = _optuna()

    def objective(trial: optuna.Trial) -> tuple[float, float]:
        params = {
            dim.name: trial.suggest_float(dim.name, dim.low, dim.high, log=dim.log)
            for dim in controller.space
        }
        result = evaluate(config, config.train, controller, params)
        trial.set_user_attr("failures", result["failures"])
        return result["rms"], result["tv"]

    def advance(study: optuna.Study, trial: optuna.trial.FrozenTrial) -> None:
        bar.update(1)

    remaining = trials - len(study.trials)
    if remaining > 0:
        study.optimize(
            objective,
            n_trials=remaining,
            callbacks=[api.study.MaxTrialsCallback(trials, states=None), advance],
        )


_Cache = dict[str, dict[str, dict[str, float]]]


def _held_out(
    config: TuneConfig, controller: TunedController, params: Mapping[str, Any], cache: _Cache
) -> dict[str, float]:
    """Validation and test objectives of a point, evaluated once per distinct point."""
    key = json.dumps(dict(params), sort_keys=True)
    if key not in cache:
        cache[key] = {
            name: evaluate(config, config.axes(name), controller, params)
            for name in SCENARIO_SETS[1:]
        }
    out: dict[str, float] = {}
    for name, result in cache[key].items():
        out.update(_prefixed(name, result))
    return out


def _rows(
    config: TuneConfig, controller: TunedController, studies: Mapping[int, optuna.Study]
) -> list[dict[str, Any]]:
    entry = controller.entry
    cache: _Cache = {}  # NSGA-II can repeat a point, and seeds can meet: evaluate it once
    rows = []
    for seed, study in studies.items():
        pareto = {t.number for t in study.best_trials}
        for trial in study.trials:
            if trial.values is None:
                continue
            row = _row(
                entry.label,
                entry.name,
                seed,
                trial.number,
                "trial",
                trial.params,
                {
                    "rms": trial.values[0],
                    "tv": trial.values[1],
                    "failures": trial.user_attrs.get("failures", math.nan),
                },
            )
            row["pareto"] = trial.number in pareto
            if row["pareto"]:
                row.update(_held_out(config, controller, trial.params, cache))
            rows.append(row)
    paper = _row(
        entry.label, entry.name, -1, -1, "paper", {}, evaluate(config, config.train, controller, {})
    )
    paper.update(pareto=False, **_held_out(config, controller, {}, cache))
    rows.append(paper)
    return rows


def _prefixed(prefix: str, result: Mapping[str, float]) -> dict[str, float]:
    return {f"{prefix}_{key}": value for key, value in result.items()}


def _row(
    label: str,
    name: str,
    seed: int,
    number: int,
    kind: str,
    params: Mapping[str, Any],
    train: Mapping[str, float],
) -> dict[str, Any]:
    row: dict[str, Any] = {
        "controller": label,
        "controller_name": name,
        "seed": seed,
        "trial": number,
        "kind": kind,
        "params": json.dumps(dict(params), sort_keys=True),
    }
    for prefix in SCENARIO_SETS[1:]:
        row.update(_prefixed(prefix, dict.fromkeys(("rms", "tv", "failures"), math.nan)))
    row.update(_prefixed("train", train))
    row.update({f"param_{key}": float(value) for key, value in params.items()})
    return row


def tune(
    config: TuneConfig,
    out: str | Path,
    *,
    trials_per_dimension: int | None = None,
    progress: bool = True,
) -> pd.DataFrame:
    """Tune every controller of ``config`` into ``out`` (see the module docstring).

    Parameters
    ----------
    config : TuneConfig
        A validated tune config.
    out : str or Path
        Output folder (``tune.db``, ``tune.json``, ``pareto.parquet``,
        ``tuned-summary.csv``, ``tuned.toml``).
    trials_per_dimension : int, optional
        Trials per searched dimension (default: the config's).
    progress : bool
        Show the trials' progress (:class:`study.progress.Progress`: a bar on a terminal).

    Returns
    -------
    DataFrame
        The table written to ``pareto.parquet``.

    Raises
    ------
    UsageError
        If ``out`` was tuned with a different config, or ``trials_per_dimension`` is < 1 or
        > :data:`~study.tune.config.MAX_TRIALS_PER_DIMENSION`.
    """
    per_dimension = (
        config.trials_per_dimension if trials_per_dimension is None else (trials_per_dimension)
    )
    if not 1 <= per_dimension <= MAX_TRIALS_PER_DIMENSION:
        raise UsageError(
            f"--trials-per-dimension: got {per_dimension}, expected an integer ≥ 1 "
            f"and ≤ {MAX_TRIALS_PER_DIMENSION:,}"
        )
    folder = Path(out)
    _check_folder(config, folder)
    api = _optuna()
    api.logging.set_verbosity(api.logging.WARNING)
    logging.getLogger("optuna").propagate = False
    storage = _storage(folder / "tune.db")
    studies = {
        controller.entry.label: {
            seed: _study(config, controller, seed, storage) for seed in config.seeds
        }
        for controller in config.controllers
    }
    budgets = {c.entry.label: config.trials(c, per_dimension) for c in config.controllers}
    total = sum(
        max(0, budgets[label] - len(study.trials))
        for label, by_seed in studies.items()
        for study in by_seed.values()
    )
    with Progress(total, f"tune {config.name}", "trial", enabled=progress) as bar:
        for controller in config.controllers:
            label = controller.entry.label
            for seed, study in studies[label].items():
                bar.describe(f"{label} seed {seed}")
                _optimise(config, controller, study, budgets[label], bar)
    rows = [
        row
        for controller in config.controllers
        for row in _rows(config, controller, studies[controller.entry.label])
    ]
    table = choose_points(pd.DataFrame(rows), config.budget_controller)
    table["fingerprint"] = config.fingerprint
    write_tune_table(folder, table)
    summary = tuned_summary(table)
    summary.to_csv(folder / SUMMARY_FILE, index=False)
    write_tuned(summary, folder / "tuned.toml", config)
    return table
