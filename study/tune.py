"""``afsmc-study tune [CONFIG] [--out DIR] [--trials N]``: equal-budget tuning, Pareto fronts.

Every controller of the tune config (:mod:`study.tune_config`, default ``tune``) gets the same
optimiser: Optuna's NSGA-II (``population`` from the config; with ``trials`` ≤ population it is
random search, so the bundled configs run several generations), the same number of trials and
the same seed, minimising two objectives on the training scenarios:

* tail RMS: the mean over scenarios of the metric ``rms_tail``
  (:func:`study.metrics.combined_tail_rms`: √((rms_tail_q1² + rms_tail_q2²)/2)), rad;
* TV(u): the mean over scenarios of the total variation of u, N.

A failed run (fall, divergence, exception) counts as :data:`PENALTY_RMS` = 1 rad and
:data:`PENALTY_TV` = 1e7 N, worse than any run that holds. Each scenario is a run of the study
machinery (:func:`study.scenarios.expand_runs`, :func:`study.runner.execute_run`) with the
base study's simulation and metric settings. The Pareto set of each controller (on the
training set) and its paper-gain point (the factory defaults, ``trial = -1``) are then
evaluated on the held-out test scenarios.

Resumable: the trials live in ``DIR/tune.db`` (Optuna's SQLite storage), one study per
controller named ``<label>-<fingerprint[:12]>`` with the fingerprint also in its user attrs; a
folder tuned with a different config is refused. ``MaxTrialsCallback`` stops each study at
``trials`` stored trials, so a resume completes the budget instead of adding to it. The
sampler is seeded from (seed, label, number of stored trials): a fresh run is reproducible
bit for bit; a resumed one is reproducible given where it stopped.

Outputs: ``DIR/pareto.parquet`` (every trial with its training objectives; Pareto and paper
points with their test objectives) and ``DIR/tuned.toml`` (rule: :mod:`study.tuned_params`).
The command is :mod:`cli.tune`.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import optuna
import pandas as pd
from tqdm import tqdm

from study.config_axes import Axes, derive_seed
from study.errors import UsageError
from study.runner import execute_run
from study.scenarios import expand_runs
from study.tune_config import TuneConfig, TunedController
from study.tuned_params import choose_points, write_tuned

__all__ = ["PENALTY_RMS", "PENALTY_TV", "evaluate", "tune"]

PENALTY_RMS = 1.0
"""Tail RMS (rad) counted for a failed run."""
PENALTY_TV = 1e7
"""TV(u) (N) counted for a failed run."""


def evaluate(
    config: TuneConfig, axes: Axes, controller: TunedController, params: Mapping[str, Any]
) -> dict[str, float]:
    """Objectives of ``controller`` with ``params`` (over its fixed ones) on the ``axes``.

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


def _study(config: TuneConfig, controller: TunedController, storage: str) -> optuna.Study:
    label = controller.entry.label
    name = f"{label}-{config.fingerprint[:12]}"
    existing = optuna.study.get_all_study_names(storage)
    n_done = 0
    if name in existing:
        n_done = len(optuna.load_study(study_name=name, storage=storage).trials)
    sampler = optuna.samplers.NSGAIISampler(
        population_size=config.population, seed=derive_seed(config.seed, f"{label}:{n_done}")
    )
    study = optuna.create_study(
        study_name=name,
        storage=storage,
        load_if_exists=True,
        directions=["minimize", "minimize"],
        sampler=sampler,
    )
    stored = study.user_attrs.get("fingerprint")
    if stored is None:
        study.set_user_attr("fingerprint", config.fingerprint)
    elif stored != config.fingerprint:  # pragma: no cover - the name carries it too
        raise UsageError(
            f"{storage}: study {name!r} has fingerprint {stored}, expected {config.fingerprint}"
        )
    return study


def _check_folder(config: TuneConfig, out: Path) -> None:
    meta = out / "tune.json"
    if meta.is_file():
        stored = json.loads(meta.read_text(encoding="utf-8"))
        if stored.get("fingerprint") != config.fingerprint:
            raise UsageError(
                f"--out {out}: tuned with another config (fingerprint "
                f"{stored.get('fingerprint', '?')[:12]}, this one {config.fingerprint[:12]}); "
                "expected the same config or a new folder"
            )
    out.mkdir(parents=True, exist_ok=True)
    meta.write_text(
        json.dumps(
            {
                "fingerprint": config.fingerprint,
                "config": config.file,
                "config_sha256": config.sha256,
                "config_text": config.text,
            },
            indent=2,
        ),
        encoding="utf-8",
    )


def _optimise(
    config: TuneConfig, controller: TunedController, study: optuna.Study, trials: int, bar: tqdm
) -> None:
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
            callbacks=[optuna.study.MaxTrialsCallback(trials, states=None), advance],
        )


def _rows(
    config: TuneConfig, controller: TunedController, study: optuna.Study
) -> list[dict[str, Any]]:
    pareto = {t.number for t in study.best_trials}
    entry = controller.entry
    rows = []
    tested: dict[str, dict[str, float]] = {}  # NSGA-II can repeat a point: test it once
    for trial in study.trials:
        if trial.values is None:
            continue
        row = _row(
            entry.label,
            entry.name,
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
            if row["params"] not in tested:
                tested[row["params"]] = evaluate(config, config.test, controller, trial.params)
            row.update(_prefixed("test", tested[row["params"]]))
        rows.append(row)
    paper = _row(
        entry.label, entry.name, -1, "paper", {}, evaluate(config, config.train, controller, {})
    )
    paper.update(pareto=False, **_prefixed("test", evaluate(config, config.test, controller, {})))
    rows.append(paper)
    return rows


def _prefixed(prefix: str, result: Mapping[str, float]) -> dict[str, float]:
    return {f"{prefix}_{key}": value for key, value in result.items()}


def _row(
    label: str,
    name: str,
    number: int,
    kind: str,
    params: Mapping[str, Any],
    train: Mapping[str, float],
) -> dict[str, Any]:
    row: dict[str, Any] = {
        "controller": label,
        "controller_name": name,
        "trial": number,
        "kind": kind,
        "params": json.dumps(dict(params), sort_keys=True),
        "test_rms": math.nan,
        "test_tv": math.nan,
        "test_failures": math.nan,
    }
    row.update(_prefixed("train", train))
    row.update({f"param_{key}": float(value) for key, value in params.items()})
    return row


def tune(
    config: TuneConfig, out: str | Path, *, trials: int | None = None, progress: bool = True
) -> pd.DataFrame:
    """Tune every controller of ``config`` into ``out`` (see the module docstring).

    Parameters
    ----------
    config : TuneConfig
        A validated tune config.
    out : str or Path
        Output folder (``tune.db``, ``tune.json``, ``pareto.parquet``, ``tuned.toml``).
    trials : int, optional
        Trials per controller (default: the config's).
    progress : bool
        Show a tqdm progress bar of the trials.

    Returns
    -------
    DataFrame
        The table written to ``pareto.parquet``.

    Raises
    ------
    ValueError
        If ``out`` was tuned with a different config, or ``trials`` < 1.
    """
    budget = config.trials if trials is None else trials
    if budget < 1:
        raise UsageError(f"--trials: got {budget}, expected an integer ≥ 1")
    folder = Path(out)
    _check_folder(config, folder)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    logging.getLogger("optuna").propagate = False
    storage = f"sqlite:///{(folder / 'tune.db').resolve()}"
    studies = [_study(config, controller, storage) for controller in config.controllers]
    total = sum(max(0, budget - len(study.trials)) for study in studies)
    with tqdm(
        total=total,
        desc=f"tune {config.name}",
        unit="trial",
        disable=not progress,
        dynamic_ncols=True,
    ) as bar:
        for controller, study in zip(config.controllers, studies, strict=True):
            bar.set_postfix_str(controller.entry.label)
            _optimise(config, controller, study, budget, bar)
    rows = [
        row
        for controller, study in zip(config.controllers, studies, strict=True)
        for row in _rows(config, controller, study)
    ]
    table = choose_points(pd.DataFrame(rows), config.budget_controller)
    table["fingerprint"] = config.fingerprint
    table.to_parquet(folder / "pareto.parquet", index=False)
    write_tuned(table, folder / "tuned.toml", config)
    return table
