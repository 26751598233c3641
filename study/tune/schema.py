"""Every table and key of a tune config, with its type, default and meaning, declared once.

:mod:`study.tune.config` validates; this module describes, in the form of
:mod:`study.config.schema` (whose :func:`~study.config.schema.render_rst` renders it for the
documentation). ``tests/test_tune.py`` holds the keys here equal to the parser's.
"""

from __future__ import annotations

from study.config.schema import ConfigKey, ConfigTable
from study.config.validation import MAX_RK4_STEPS, MAX_SAMPLES

__all__ = ["TUNE_SCHEMA"]

K = ConfigKey
_AXES = (
    "An ``[axes]`` table as in study configs (disturbance, mass, initial_angles, "
    "measurement_noise, u_max, track_limit, Ts, plant): the full factorial of its values."
)

TUNE_SCHEMA: tuple[ConfigTable, ...] = (
    ConfigTable(
        "(top level)",
        "file",
        "The sections of a tune config, all required. No scenario may be in two of "
        "``[train]``, ``[validation]`` and ``[test]`` (a disturbance is compared by its "
        "content, not its label): a shared one is an error naming both sets and the scenario.",
        (
            K("tune", "table", "required", "The optimiser, its budget and seeds, the cap."),
            K("train", "table", "required", "What the optimiser minimises. " + _AXES),
            K(
                "validation",
                "table",
                "required",
                "What chooses one point per controller, and where the effort cap is "
                "measured. " + _AXES,
            ),
            K(
                "test",
                "table",
                "required",
                "Held out: evaluated and reported for every Pareto point and the chosen "
                "one, never used to choose. " + _AXES,
            ),
            K("controllers", "array of tables", "required", "The controllers tuned."),
        ),
    ),
    ConfigTable(
        "tune",
        "table",
        "The tuning as a whole.",
        (
            K("name", "string", "the file's stem", "Name of the tuning."),
            K(
                "base",
                "string",
                "required",
                "A study config (bundled name or path, relative to this file) whose "
                "``[simulation]`` and ``[metrics]`` every run uses; its ``[study] seed`` "
                "derives the noise seeds left out of the scenario tables. A file that is not "
                "a study config is refused by name, nothing of its content echoed.",
            ),
            K(
                "T",
                "number > Ts",
                "the base's",
                f"Run duration, s; within a study config's limits: T / Ts ≤ {MAX_SAMPLES:,} "
                f"samples and T / Ts × substeps ≤ {MAX_RK4_STEPS:,} RK4 steps (the base's Ts "
                "and substeps).",
            ),
            K("tail_start", "number in [0, T]", "the base's", "Start of the metric tail, s."),
            K(
                "seeds",
                "list of int in [0, 2³²), distinct",
                "required",
                "The tuning seeds: one Optuna study per (controller, seed), the sampler seeded "
                "with the seed alone, so every controller gets the same seeds. May be "
                "extended on resume.",
            ),
            K(
                "trials_per_dimension",
                "int in [1, 10,000]",
                "16",
                "A controller's trials per seed are this times its number of searched "
                "parameters. May be extended on resume (``--trials-per-dimension``, "
                "also at most 10,000).",
            ),
            K("population", "int ≥ 2", "8", "NSGA-II population size."),
            K(
                "budget_controller",
                "string",
                "the first label",
                "The label whose paper-gain validation TV(u) is the effort cap of the choice.",
            ),
        ),
    ),
    ConfigTable(
        "controllers",
        "array of tables",
        "One entry per tuned controller.",
        (
            K("name", "string", "required", "A registered controller."),
            K("label", "string", "the name", "Label in tables, figures and tuned.toml."),
            K("params", "table", "{}", "Fixed keyword overrides of the controller's factory."),
            K(
                "space",
                "table",
                "required",
                "The searched parameters: ``{parameter = {low, high, log}}``; none may be "
                "fixed in ``params``, and each should change the training objectives "
                "(``afsmc-study tune CONFIG --check-dimensions``).",
            ),
        ),
    ),
    ConfigTable(
        "controllers.space.<parameter>",
        "table",
        "One searched parameter, a float; the controller must accept both ends.",
        (
            K("low", "number (> 0 if log)", "required", "Lower end of the range."),
            K("high", "number > low", "required", "Upper end of the range."),
            K("log", "bool", "false", "Sample on a log scale."),
        ),
    ),
)
"""The tables of a tune config, in the order of the reference."""
