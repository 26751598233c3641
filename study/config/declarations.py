"""Every declared key of a study config, table by table (the kinds: :mod:`study.config.keys`).

Each table is a dict from key name to declaration, in the order of the reference; the parser
reads each key through its declaration and looks the dict up when it parses (a test may
replace one), the schema (:mod:`study.config.schema`) describes each key from it, and the
parser's key tuples (``SIMULATION_KEYS`` …) are the dicts' keys. :data:`DECLARED` holds the
tables by their dotted path; every key of those tables is declared here and nowhere else, but
the structured ones :data:`STRUCTURED` names (a table, a list or a label: the schema describes
them, its defaults read from the parser's constants), ``tests/test_config_keys.py``.

``axes.disturbance``'s defaults are the model's (:class:`afsmc.signals.disturbances.Disturbance`
applies them; the parser checks the keys written by their declared bounds and passes them on).
``[metrics]``'s numbers default to None: :func:`study.sim.metrics.compute_metrics` applies its
own defaults (the run ids record None), and the layers keep ``study.config`` from importing
``study.sim``; their ``absent`` words are held equal to those defaults by a test.
"""

from __future__ import annotations

import math
from typing import TypeVar

from afsmc.signals.disturbances import DISTURBANCE_KINDS, Disturbance
from study.config.keys import (
    BoolKey,
    DeclaredKey,
    ListKey,
    NumberKey,
    RangeKey,
    StringKey,
)
from study.config.validation import MAX_COMPONENTS, MAX_RUNS, MAX_SEED, MAX_SUBSTEPS, MAX_TEXT

__all__ = [
    "DECLARED",
    "DISTURBANCE",
    "METRICS",
    "NOISE",
    "OUTPUT",
    "REFERENCE_CHOICES",
    "REPORT",
    "SAMPLING",
    "SCENARIO",
    "SIMULATION",
    "STRUCTURED",
    "STUDY",
    "declared",
    "sampling_ranges",
]


def _table(*keys: DeclaredKey) -> dict[str, DeclaredKey]:
    return {key.name: key for key in keys}


def _seed(meaning: str, default: int | None = 0, absent: str = "") -> NumberKey:
    return NumberKey(
        "seed", default, meaning, minimum=0, maximum=MAX_SEED, integer=True, absent=absent
    )


STUDY = _table(
    StringKey("name", None, "Name of the study, shown in reports.", absent="the file's stem"),
    StringKey(
        "description", "", "One line describing the study.", non_empty=False, max_length=MAX_TEXT
    ),
    _seed(
        "Seed from which every random seed not given is derived "
        "(noise disturbances, measurement noise), by content, not by position."
    ),
)
"""``[study]``."""

REFERENCE_CHOICES = ("paper", "exciting", "plant")
"""The words ``[simulation] reference`` takes (else a table)."""

SIMULATION = _table(
    NumberKey("T", 20.0, "Duration of a run (the paper: 20).", "s", 0.0, exclusive=True),
    NumberKey(
        "Ts",
        1e-3,
        "Controller sample period (zero-order hold).",
        "s",
        0.0,
        exclusive=True,
        maximum_key="T",
    ),
    NumberKey(
        "substeps",
        1,
        "RK4 steps of the plant per sample.",
        minimum=1,
        maximum=MAX_SUBSTEPS,
        integer=True,
    ),
    StringKey(
        "reference",
        "paper",
        "The reference: ``plant``, each run's plant's own default reference (the arm's "
        "q_d = (30° (1 − cos 2πt), 45° (1 − cos 2πt)); the catalogue lists every plant's); "
        "the paper's printed "
        "q_d = ((π/15) sin t, (π/10) cos t); the exciting multisine for identification, "
        "q_d1 = 0.16 sin(0.7 t) + 0.10 sin(1.9 t + π/3) + 0.07 sin(3.7 t + 2π/3), "
        "q_d2 = 0.15 sin(0.9 t + π/2) + 0.09 sin(2.3 t + 5π/6) + 0.06 sin(4.3 t + π/6) "
        "rad (peaks over 0–20 s: |q_d| 0.301 rad, |q̇_d| 0.551 rad/s, |q̈_d| 1.65 rad/s²); "
        "or a sinusoid or multisine table (below).",
        choices=REFERENCE_CHOICES,
        or_table=True,
    ),
    NumberKey(
        "tail_start",
        None,
        "Start of the tail window of the tail metrics.",
        "s",
        0.0,
        maximum_key="T",
        absent="T/2",
    ),
)
"""``[simulation]``."""

METRICS = _table(
    NumberKey(
        "settle_band",
        None,
        "Band of the settling time.",
        "rad",
        0.0,
        exclusive=True,
        absent="0.02",
    ),
    NumberKey(
        "chatter_cutoff_hz",
        None,
        "Cut-off above which the spectrum of u counts as chattering.",
        "Hz",
        0.0,
        exclusive=True,
        absent="25.0",
    ),
    NumberKey(
        "track_band",
        None,
        "A run *tracks* when it succeeds and max |e_i| ≤ track_band over the whole tail.",
        "rad",
        0.0,
        exclusive=True,
        absent="0.05",
    ),
    BoolKey(
        "learning",
        False,
        "Replay each run of a controller that learns a model (afsmc, afsmc-cl) for the "
        "learning metrics: f_error_ratio, gain_error_ratio, gain_mismatch_ratio, "
        "learned_share and the basis norms xi_f_min/mean, xi_g_min/mean.",
    ),
)
"""``[metrics]`` (its numbers' None: :func:`study.sim.metrics.compute_metrics`'s default)."""

OUTPUT = _table(
    NumberKey(
        "store_every",
        10,
        "Store every n-th sample of the time series (at most the samples of a run, "
        "T / Ts; the default is 10, or T / Ts if fewer).",
        minimum=1,
        maximum_key="T / Ts",
        integer=True,
        capped=True,
    ),
    BoolKey("timeseries", True, "Store the time series at all."),
    BoolKey("full_nominal", True, "Also store the nominal runs at full rate."),
)
"""``[output]``."""

REPORT = _table(
    StringKey("title", None, "Title of the report.", absent='"Study report: <study name>"'),
    StringKey(
        "reference",
        None,
        "The controller the paired comparisons of the report are made against "
        "(one of the study's labels).",
        kind="controller label",
        absent="the first controller",
    ),
    NumberKey(
        "equivalence",
        0.01,
        "Practical-equivalence margin: a paired median ratio within 1 ± this is a tie.",
        minimum=0.0,
        maximum=0.5,
        exclusive_max=True,
    ),
    ListKey(
        "within_cell",
        "Axes of ``[axes]`` (e.g. ``initial_angles``) whose values are repeats within "
        "one independent unit rather than independent scenarios.",
        "list of axis names",
    ),
)
"""``[report]``."""

_ANGLE = math.pi / 2
SAMPLING: dict[str, DeclaredKey] = _table(
    NumberKey(
        "n",
        None,
        "Number of draws (at most the runs a study may have without ``--max-runs``).",
        minimum=1,
        maximum=MAX_RUNS,
        integer=True,
        absent="required",
    ),
    _seed("Seed of the Latin hypercube."),
    RangeKey("m0", 1, "carriage-mass factor", minimum=0.0, exclusive=True, maximum=math.inf),
    RangeKey("m1", 1, "pendulum-mass factor", minimum=0.0, exclusive=True, maximum=math.inf),
    RangeKey("l", 1, "length factor", minimum=0.0, exclusive=True, maximum=math.inf),
    RangeKey(
        "amplitude",
        0,
        "sinusoidal disturbance amplitude",
        "N·m",
        minimum=0.0,
        maximum=math.inf,
    ),
    RangeKey("frequency", 0.5, "disturbance frequency", "Hz", minimum=0.0, maximum=math.inf),
    RangeKey("phase", 0, "disturbance phase", "rad", minimum=-2 * math.pi, maximum=2 * math.pi),
    RangeKey("q1_0", 0.2, "initial angle q1", "rad", -_ANGLE, True, _ANGLE, True),
    RangeKey("q2_0", 0.2, "initial angle q2", "rad", -_ANGLE, True, _ANGLE, True),
)
"""``[sampling]``: the number of draws, their seed and the sampled dimensions (its ranges, in
the order of the draws' columns; a dimension's default is its value when the table leaves it
out)."""


def sampling_ranges() -> dict[str, RangeKey]:
    """The sampled dimensions of :data:`SAMPLING` as they are now, in order.

    Returns
    -------
    dict of str to RangeKey
        Dimension name → its declaration, in the order of the draws' columns.
    """
    return {name: key for name, key in SAMPLING.items() if isinstance(key, RangeKey)}


NOISE = _table(
    NumberKey("q", 0, "Standard deviation on the angles.", "rad", 0.0),
    NumberKey("qdot", 0, "Standard deviation on the rates.", "rad/s", 0.0),
    _seed("Seed (default: from the study seed and q, qdot).", None, absent="derived"),
)
"""``axes.measurement_noise`` (also a scenario's ``measurement_noise``)."""

_NO_DISTURBANCE = Disturbance()
DISTURBANCE = _table(
    StringKey("label", None, "Label in tables, unique on the axis.", absent="the kind"),
    StringKey("kind", _NO_DISTURBANCE.kind, "The kind of disturbance.", choices=DISTURBANCE_KINDS),
    NumberKey("amplitude", _NO_DISTURBANCE.amplitude[0], "a_i, N·m (RMS for noise).", pair=True),
    NumberKey("t_on", _NO_DISTURBANCE.t_on, "Start of a step or impulse.", "s", 0.0),
    NumberKey(
        "width", _NO_DISTURBANCE.width, "Width of an impulse, s (> 0 for an impulse).", minimum=0.0
    ),
    NumberKey(
        "frequency",
        _NO_DISTURBANCE.frequency,
        "Frequency of a sinusoid, Hz (> 0 for a sinusoid).",
        minimum=0.0,
    ),
    NumberKey("phase", _NO_DISTURBANCE.phase, "Phase of a sinusoid.", "rad"),
    NumberKey(
        "cutoff", _NO_DISTURBANCE.cutoff, "Band limit of noise, Hz (> 0 for noise).", minimum=0.0
    ),
    _seed("Seed of noise (default: from the study seed and the label).", None, absent="derived"),
    NumberKey(
        "components",
        _NO_DISTURBANCE.components,
        f"Number of sinusoids summed into noise (at most {MAX_COMPONENTS}: each one "
        "is evaluated at every RK4 stage).",
        minimum=1,
        maximum=MAX_COMPONENTS,
        integer=True,
    ),
)
"""``axes.disturbance`` (also a scenario's ``disturbance``). Its defaults are the model's
(:class:`~afsmc.signals.disturbances.Disturbance`, which applies them: the parser checks the
keys written and passes them on, so the run ids keep what the config wrote)."""

SCENARIO = _table(
    StringKey("label", None, "Label, unique among the scenarios.", absent='"scenario-<i>"'),
    StringKey(
        "plant",
        "paper",
        "True plant: a registered plant (``paper``, ``rigid``, ``arm`` or a plugin's).",
    ),
    NumberKey("u_max", math.inf, "Actuator saturation.", "N", 0.0, exclusive=True, allow_inf=True),
    NumberKey(
        "track_limit",
        math.inf,
        "Carriage track half-length.",
        "m",
        0.0,
        exclusive=True,
        allow_inf=True,
    ),
    NumberKey(
        "Ts",
        None,
        "Controller sample period.",
        "s",
        0.0,
        exclusive=True,
        maximum_key="T",
        absent="simulation.Ts",
    ),
)
"""The scalar keys of a ``[[scenarios]]`` entry (its others: :data:`STRUCTURED`)."""

STRUCTURED: dict[str, tuple[str, ...]] = {
    "scenarios": (
        "controllers",
        "disturbance",
        "mass",
        "initial_angles",
        "measurement_noise",
        "friction",
        "actuator",
        "sensor",
    ),
}
"""The keys of a declared table that are not scalars (a table, a list or an axis entry's
label): the schema describes them, its defaults read from the parser's constants."""

DECLARED: dict[str, dict[str, DeclaredKey]] = {
    "study": STUDY,
    "simulation": SIMULATION,
    "metrics": METRICS,
    "output": OUTPUT,
    "report": REPORT,
    "sampling": SAMPLING,
    "axes.measurement_noise": NOISE,
    "axes.disturbance": DISTURBANCE,
    "scenarios": SCENARIO,
}
"""The declared tables by dotted path: each key of each is declared above (or, not a scalar,
named in :data:`STRUCTURED`)."""


_Kind = TypeVar("_Kind", NumberKey, BoolKey, StringKey, ListKey, RangeKey)


def declared(table: dict[str, DeclaredKey], name: str, kind: type[_Kind]) -> _Kind:
    """The declaration of ``name`` in ``table`` as it is now, of the kind ``kind``.

    Parameters
    ----------
    table : dict of str to DeclaredKey
        A declared table (e.g. :data:`SIMULATION`).
    name : str
        The key's name in it.
    kind : type
        The declaration's class the caller reads it as (:class:`~study.config.keys.NumberKey`,
        :class:`~study.config.keys.BoolKey`, :class:`~study.config.keys.StringKey`,
        :class:`~study.config.keys.ListKey` or :class:`~study.config.keys.RangeKey`).

    Returns
    -------
    NumberKey, BoolKey, StringKey, ListKey or RangeKey
        The declaration, an instance of ``kind``.

    Raises
    ------
    TypeError
        If ``name`` is declared as another kind (a declaration and its parser disagree).
    """
    key = table[name]
    if not isinstance(key, kind):
        raise TypeError(f"config key {name!r}: declared as {type(key).__name__}, read as {kind}")
    return key
