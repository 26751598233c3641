"""The realism study under a real drive and a real encoder: who holds, who degrades, and how
chattering ranks when the actuator is real.

The realism config lists a fractional design as ``[[scenarios]]`` whose labels start with
``"hardware "`` (:data:`DESIGN_PREFIX`): delay × actuator × noise × friction × encoder, a
16-point orthogonal array of resolution III on the rigid plant, from two starts. Its all-ideal
point is the factorial's own run (rigid plant, nominal, no noise, no saturation, no
disturbance) and is taken from the factorial. Because the array is balanced, the runs at one
level of a factor see every level of each other factor equally often, so the ratio of the
median tail RMS at a level to that at the factor's baseline is that factor's main effect (its
interactions are aliased with other main effects: the design says which factor matters, not
how two combine). Every figure here is a median over the design's runs with the counts it
rests on; none is a test.

The ``"Ts sweep: "`` scenarios (:data:`SWEEP_PREFIX`) run the switching controllers at
Ts = 0.25–2 ms with the ideal and a 50 Hz drive; the 1 ms ideal-drive point is again the
factorial's run.
"""

from __future__ import annotations

import inspect
import math
import tomllib
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
from scipy.stats import spearmanr

from reports.render.numbers import format_number
from reports.render.tables import Cell, Table
from reports.render.words import article, count_words, join_words
from study.run.paper import PAPER_X0
from study.sim.metrics import compute_metrics

__all__ = [
    "DESIGN_PREFIX",
    "FACTORS",
    "SWEEP_PREFIX",
    "FactorEffect",
    "chatter_cutoff",
    "chattering_table",
    "design_frame",
    "factor_effects",
    "hardware_findings",
    "hardware_table",
    "sweep_frame",
    "sweep_table",
]

DESIGN_PREFIX = "hardware "
"""Label prefix of the design's explicit scenarios."""
SWEEP_PREFIX = "Ts sweep: "
"""Label prefix of the sample-period sweep's explicit scenarios."""
FACTORS = {
    "delay": "delay",
    "drive": "drive",
    "noise": "noise",
    "friction": "friction",
    "encoder": "encoder",
}
"""The design's factors → their names in text."""


def chatter_cutoff(manifest: dict[str, Any]) -> float:
    """The study's ``[metrics] chatter_cutoff_hz`` from its manifest's config text, Hz (the
    metric's own default when the config does not set it).

    Parameters
    ----------
    manifest : dict
        The study's manifest; its ``config_text`` entry (the config as TOML text) is read.

    Returns
    -------
    float
        The cut-off, Hz: the default of :func:`study.sim.metrics.compute_metrics` (25 Hz)
        when ``config_text`` is missing, is not valid TOML or does not set it.
    """
    default = inspect.signature(compute_metrics).parameters["chatter_cutoff_hz"].default
    text = manifest.get("config_text")
    if not isinstance(text, str):
        return float(default)
    try:
        value = tomllib.loads(text).get("metrics", {}).get("chatter_cutoff_hz", default)
    except tomllib.TOMLDecodeError:
        return float(default)
    return float(value)


def _ideal_factorial(df: pd.DataFrame) -> pd.DataFrame:
    """The factorial's runs at the design's all-ideal point (rigid plant, nominal)."""
    if "scenario" not in df.columns:
        return df.iloc[0:0]
    mask = (df["scenario"] == "axes") & (df["plant"] == "rigid")
    for column, value in (("m0_factor", 1.0), ("m1_factor", 1.0), ("l_factor", 1.0)):
        if column in df.columns:
            mask &= df[column].astype(float) == value
    mask &= df["noise_q"].astype(float) == 0.0
    mask &= np.isinf(df["u_max"].astype(float))
    if "track_limit" in df.columns:
        mask &= np.isinf(df["track_limit"].astype(float))
    if "disturbance_kind" in df.columns:
        mask &= df["disturbance_kind"] == "none"
    return df[mask]


def _with_factors(runs: pd.DataFrame) -> pd.DataFrame:
    runs = runs.copy()
    runs["delay_ms"] = runs["delay"].astype(float) * 1e3 if "delay" in runs else 0.0
    runs["drive"] = runs.get("actuator", "ideal")
    runs["noise"] = np.where(runs["noise_q"].astype(float) > 0, "on", "off")
    runs["friction_on"] = np.where(runs["friction"] != "none", "on", "off")
    counts = runs["encoder_counts"].astype(float) if "encoder_counts" in runs else 0.0
    runs["encoder"] = np.where(counts > 0, "on", "off")
    runs["delay_level"] = [f"{format_number(v)} ms" for v in runs["delay_ms"]]
    return runs


def design_frame(df: pd.DataFrame) -> pd.DataFrame:
    """The design's runs with one column per factor level.

    Parameters
    ----------
    df : DataFrame
        The realism study's metrics table.

    Returns
    -------
    DataFrame
        The ``"hardware "`` scenarios' runs and the factorial's all-ideal runs from the same
        starts, with ``delay_level``, ``drive``, ``noise``, ``friction_on`` and ``encoder``;
        empty when the study has no such design.
    """
    if "scenario" not in df.columns:
        return df.iloc[0:0]
    design = df[df["scenario"].astype(str).str.startswith(DESIGN_PREFIX)]
    if design.empty:
        return design
    starts = set(zip(design["q1_0"], design["q2_0"], strict=True))
    ideal = _ideal_factorial(df)
    ideal = ideal[[(a, b) in starts for a, b in zip(ideal["q1_0"], ideal["q2_0"], strict=True)]]
    ideal = ideal[ideal["controller"].isin(set(design["controller"]))]
    return _with_factors(pd.concat([design, ideal], ignore_index=True))


_LEVEL_COLUMN = {
    "delay": "delay_level",
    "drive": "drive",
    "noise": "noise",
    "friction": "friction_on",
    "encoder": "encoder",
}


@dataclass(frozen=True)
class FactorEffect:
    """One controller, one factor: its worst level against its baseline.

    Attributes
    ----------
    controller : str
        The controller's label.
    factor : str
        The factor, a key of :data:`FACTORS`.
    level : str
        The level compared (the harshest: largest delay, slowest drive, on).
    baseline : str
        The factor's baseline level (smallest delay, the ideal drive, off).
    ratio : float
        Median tail RMS over the held runs at ``level`` / that at ``baseline`` (NaN when
        either side held none).
    held : int
        Runs held at ``level``.
    runs : int
        Runs run at ``level``.
    held_base : int
        Runs held at ``baseline``.
    runs_base : int
        Runs run at ``baseline``.
    """

    controller: str
    factor: str
    level: str
    baseline: str
    ratio: float
    held: int
    runs: int
    held_base: int
    runs_base: int


def _levels(design: pd.DataFrame, factor: str) -> tuple[str, str]:
    """(harshest level, baseline) of ``factor`` in ``design``."""
    if factor == "delay":
        values = sorted(set(design["delay_ms"].astype(float)))
        return f"{format_number(values[-1])} ms", f"{format_number(values[0])} ms"
    if factor == "drive":
        real = design[design["drive"] != "ideal"]
        slowest = real.sort_values("actuator_bandwidth")["drive"].iloc[0] if len(real) else "ideal"
        return str(slowest), "ideal"
    return "on", "off"


def _tail(runs: pd.DataFrame) -> float:
    held = runs[runs["success"].astype(bool)]["rms_tail"].astype(float)
    return float(np.median(held)) if len(held) else math.nan


def factor_effects(design: pd.DataFrame) -> list[FactorEffect]:
    """Every controller's main effect of every factor on tail RMS (module docstring).

    Parameters
    ----------
    design : DataFrame
        :func:`design_frame`.

    Returns
    -------
    list of FactorEffect
        Controllers in table order, factors in :data:`FACTORS` order.
    """
    out = []
    for controller in dict.fromkeys(design["controller"]):
        mine = design[design["controller"] == controller]
        for factor in FACTORS:
            level, baseline = _levels(design, factor)
            column = _LEVEL_COLUMN[factor]
            at, base = mine[mine[column] == level], mine[mine[column] == baseline]
            tail_at, tail_base = _tail(at), _tail(base)
            out.append(
                FactorEffect(
                    controller,
                    factor,
                    level,
                    baseline,
                    tail_at / tail_base if tail_base > 0 else math.nan,
                    int(at["success"].astype(bool).sum()),
                    len(at),
                    int(base["success"].astype(bool).sum()),
                    len(base),
                )
            )
    return out


def _ratio_text(value: float) -> str:
    return "–" if not math.isfinite(value) else f"{format_number(value)}×"


def _starts(runs: pd.DataFrame) -> int:
    """How many initial angles (q1_0, q2_0) ``runs`` start from."""
    return len(set(zip(runs["q1_0"], runs["q2_0"], strict=True)))


def _plants(runs: pd.DataFrame) -> str:
    """``"the rigid plant"``, ``"the paper and rigid plants"``: the plants ``runs`` ran on."""
    plants = sorted({str(p) for p in runs["plant"]}) if "plant" in runs else []
    if not plants:
        return "the plant"
    return f"the {join_words(plants)} plant{'s' if len(plants) > 1 else ''}"


def _array_text(design: pd.DataFrame) -> str:
    """``"16-point orthogonal array"``: the design's distinct factor-level points, and whether
    every two factors see each pair of their levels equally often (an orthogonal array of
    strength 2, so a main effect is a ratio of balanced medians) or not (a design)."""
    columns = list(_LEVEL_COLUMN.values())
    points = design[columns].drop_duplicates()
    orthogonal = True
    for i, a in enumerate(columns):
        for b in columns[i + 1 :]:
            cells = points.groupby([a, b]).size()
            full = points[a].nunique() * points[b].nunique()
            orthogonal &= len(cells) == full and cells.nunique() == 1
    return f"{len(points)}-point {'orthogonal array' if orthogonal else 'design'}"


def _encoder_text(design: pd.DataFrame) -> str:
    """``"a 4,096-count encoder with a filtered-difference rate"``, from the design's encoder
    counts and the rate estimate of its runs with an encoder."""
    counts = pd.to_numeric(design.get("encoder_counts", pd.Series(dtype=float)), errors="coerce")
    with_encoder = design[counts > 0]
    values = sorted({int(c) for c in counts[counts > 0]})
    if not values:
        return "an encoder"
    numbers = " or ".join(f"{c:,}" for c in values)
    text = f"{article(numbers)} {numbers}-count encoder"
    if "rate_estimate" not in with_encoder:
        return text
    rates = []
    for estimate, cutoff in zip(
        with_encoder["rate_estimate"],
        with_encoder.get("rate_cutoff", pd.Series(math.inf, index=with_encoder.index)),
        strict=True,
    ):
        if estimate != "difference":
            rates.append(f"{estimate} rate")
        elif math.isfinite(float(cutoff)):
            rates.append("filtered-difference rate")
        else:
            rates.append("raw-difference rate")
    return f"{text} with a {' or a '.join(dict.fromkeys(rates))}"


def _friction_text(design: pd.DataFrame) -> str:
    """``"pivot and carriage friction"``: the labels of the design's friction level."""
    labels = [str(f) for f in dict.fromkeys(design["friction"]) if f != "none"]
    return f"{' or '.join(labels)} friction" if labels else "friction"


def _sweep_setting(sweep: pd.DataFrame) -> str:
    """``"rigid plant, the paper's start"``: where the sample-period sweep ran."""
    plant = _plants(sweep).removeprefix("the ")
    starts = list(dict.fromkeys(zip(sweep["q1_0"], sweep["q2_0"], strict=True)))
    if starts == [PAPER_X0[:2]]:
        return f"{plant}, the paper's start"
    where = ", ".join(f"({format_number(float(a))}, {format_number(float(b))})" for a, b in starts)
    return f"{plant}, q(0) = {where} rad"


def hardware_table(design: pd.DataFrame) -> Table:
    """Per controller: runs held, and each factor's main effect on tail RMS with its counts.

    Parameters
    ----------
    design : DataFrame
        :func:`design_frame`.

    Returns
    -------
    Table
        Anchor ``hardware-effects``: one row per controller, its runs held and one cell per
        factor (the ratio of :class:`FactorEffect`, "–" when not finite, over the runs held
        at each side).
    """
    effects = factor_effects(design)
    columns = ["controller", "held"]
    first = [e for e in effects if e.controller == effects[0].controller] if effects else []
    columns += [f"{FACTORS[e.factor]}: {e.level} / {e.baseline}" for e in first]
    rows = []
    for controller in dict.fromkeys(e.controller for e in effects):
        mine = design[design["controller"] == controller]
        row: list = [controller, f"{int(mine['success'].astype(bool).sum())}/{len(mine)}"]
        for e in effects:
            if e.controller == controller:
                row.append(
                    (_ratio_text(e.ratio), f"held {e.held}/{e.runs} vs {e.held_base}/{e.runs_base}")
                )
        rows.append(row)
    return Table(
        "hardware-effects",
        "Under a real drive and encoder: runs held, and each factor's main effect on tail RMS",
        columns,
        rows,
        note=(
            f"The design's runs on {_plants(design)} ({_array_text(design)} × "
            f"{_starts(design)} start{'' if _starts(design) == 1 else 's'}; "
            "module reports.sections.hardware). A factor's cell: median tail RMS over the held "
            "runs at its harshest level over that at its baseline, each side over the runs that "
            "see every level of the other factors equally often; below it the runs held at each "
            "side. "
            "Descriptive medians, not tests; interactions are aliased with main effects."
        ),
    )


def _median_of(runs: pd.DataFrame, metric: str) -> float:
    held = runs[runs["success"].astype(bool)][metric].astype(float)
    return float(np.median(held)) if len(held) else math.nan


def _chatter(design: pd.DataFrame) -> pd.DataFrame:
    """Per controller: median TV(u) and HF power with the ideal drive and with the real ones."""
    rows = []
    for controller in dict.fromkeys(design["controller"]):
        mine = design[design["controller"] == controller]
        ideal, real = mine[mine["drive"] == "ideal"], mine[mine["drive"] != "ideal"]
        rows.append(
            {
                "controller": controller,
                "tv_ideal": _median_of(ideal, "u_tv"),
                "tv_real": _median_of(real, "u_tv"),
                "hf_ideal": _median_of(ideal, "u_hf_power"),
                "hf_real": _median_of(real, "u_hf_power"),
                "rate_real": _median_of(real, "u_rate_rms"),
                "held_ideal": f"{int(ideal['success'].astype(bool).sum())}/{len(ideal)}",
                "held_real": f"{int(real['success'].astype(bool).sum())}/{len(real)}",
            }
        )
    return pd.DataFrame(rows)


def chattering_table(design: pd.DataFrame, cutoff_hz: float) -> Table:
    """Chattering as the drive delivers it: TV(u), power above the cut-off, RMS du/dt.

    Parameters
    ----------
    design : DataFrame
        :func:`design_frame`.
    cutoff_hz : float
        The study's chattering cut-off, Hz (:func:`chatter_cutoff`); used in the column labels.

    Returns
    -------
    Table
        Anchor ``hardware-chattering``: one row per controller, the medians over its held
        runs with the ideal drive and with the real drives, and the runs held on each side.
    """
    table = _chatter(design)
    rows: list[list[Cell]] = [
        [
            str(r.controller),
            format_number(r.tv_ideal),
            format_number(r.tv_real),
            format_number(r.hf_ideal),
            format_number(r.hf_real),
            format_number(r.rate_real),
            f"{r.held_ideal} · {r.held_real}",
        ]
        for r in table.itertuples()
    ]
    return Table(
        "hardware-chattering",
        "Chattering of the force the plant feels, with the ideal drive and with a real one",
        [
            "controller",
            "TV(u), ideal drive (N)",
            "TV(u), real drive (N)",
            f"power > {format_number(cutoff_hz)} Hz, ideal (N²)",
            f"power > {format_number(cutoff_hz)} Hz, real (N²)",
            "RMS du/dt, real (N/s)",
            "held: ideal · real",
        ],
        rows,
        note=(
            "Medians over the design's held runs with the ideal drive and with the real drives "
            "(the counts in the last column), of the force the plant felt at every sample over "
            "the tail: the held command with the ideal drive, the drive's output with a real "
            "one (afsmc.hardware.actuator)."
        ),
    )


def sweep_frame(df: pd.DataFrame) -> pd.DataFrame:
    """The Ts sweep's runs with ``drive``: its scenarios and the factorial's 1 ms ideal runs.

    Parameters
    ----------
    df : DataFrame
        The realism study's metrics table.

    Returns
    -------
    DataFrame
        The ``"Ts sweep: "`` scenarios' runs and the factorial's all-ideal runs of the same
        controllers from the sweep's (first run's) start, with a ``drive`` column (the
        ``actuator``, else ``"ideal"``); empty when the study has no sweep.
    """
    if "scenario" not in df.columns:
        return df.iloc[0:0]
    sweep = df[df["scenario"].astype(str).str.startswith(SWEEP_PREFIX)]
    if sweep.empty:
        return sweep
    ideal = _ideal_factorial(df)
    ideal = ideal[
        ideal["controller"].isin(set(sweep["controller"]))
        & (ideal["q1_0"] == sweep["q1_0"].iloc[0])
        & (ideal["q2_0"] == sweep["q2_0"].iloc[0])
    ]
    runs = pd.concat([sweep, ideal], ignore_index=True)
    runs["drive"] = runs.get("actuator", "ideal")
    return runs


def sweep_table(sweep: pd.DataFrame, cutoff_hz: float) -> Table:
    """Per switching controller and drive, per Ts: TV(u), HF power and tail RMS.

    Parameters
    ----------
    sweep : DataFrame
        :func:`sweep_frame`.
    cutoff_hz : float
        The study's chattering cut-off, Hz (:func:`chatter_cutoff`); used in the row labels.

    Returns
    -------
    Table
        Anchor ``hardware-ts-sweep``: three rows (TV(u), HF power, tail RMS) per controller
        and drive, one column per sample period; a cell reads "fell" when its run failed and
        "–" when that controller and drive have no run at that period.
    """
    periods = sorted(set(sweep["Ts"].astype(float)))
    columns = ["controller", "drive", "metric"] + [
        f"Ts {format_number(p * 1e3)} ms" for p in periods
    ]
    rows: list[list[Cell]] = []
    groups: list[int] = []
    metrics = (
        ("u_tv", "TV(u) (N)"),
        ("u_hf_power", f"power > {format_number(cutoff_hz)} Hz (N²)"),
        ("rms_tail", "tail RMS (rad)"),
    )
    for controller in dict.fromkeys(sweep["controller"]):
        for drive in dict.fromkeys(sweep["drive"]):
            groups.append(len(rows))
            mine = sweep[(sweep["controller"] == controller) & (sweep["drive"] == drive)]
            for metric, name in metrics:
                cells = []
                for period in periods:
                    run = mine[mine["Ts"].astype(float) == period]
                    if run.empty:
                        cells.append("–")
                    elif bool(run["success"].iloc[0]):
                        cells.append(format_number(float(run[metric].iloc[0])))
                    else:
                        cells.append("fell")
                rows.append([controller, drive, name, *cells])
    return Table(
        "hardware-ts-sweep",
        "The switching controllers' sample period, with the ideal drive and a 50 Hz drive",
        columns,
        rows,
        note=(
            f"{_sweep_setting(sweep)[0].upper()}{_sweep_setting(sweep)[1:]}, one run per cell "
            "(the 1 ms ideal-drive run is the "
            "factorial's). TV(u) and the power above the cut-off are of the force the plant "
            "felt, at every sample over the tail. fell: the run failed; –: no run of that "
            "controller and drive at that sample period."
        ),
        group_rows=groups[1:],
    )


def _failure_cause(mine: pd.DataFrame) -> str:
    """What the failed runs of one controller share: the factor levels all of them have."""
    failed = mine[~mine["success"].astype(bool)]
    shared: list[str] = []
    for factor, column in _LEVEL_COLUMN.items():
        values = set(failed[column])
        if len(values) == 1 and len(set(mine[column])) > 1:
            value = next(iter(values))
            if factor == "delay":
                shared.append(f"at a delay of {value}")
            elif factor == "drive":
                shared.append(f"with the {value} drive")
            else:
                name = FACTORS[factor]
                shared.append(f"with {name}" if value == "on" else f"without {name}")
    if not shared:
        return ""
    quantity = {1: "it fell", 2: "both"}.get(len(failed), f"all {len(failed)}")
    return f" ({quantity} {join_words(shared)})"


def hardware_findings(df: pd.DataFrame, cutoff_hz: float) -> list[str]:
    """The design's and the sweep's findings, as sentences generated from the numbers.

    Parameters
    ----------
    df : DataFrame
        The realism study's metrics table.
    cutoff_hz : float
        The study's chattering cut-off (``[metrics] chatter_cutoff_hz``).

    Returns
    -------
    list of str
        Empty when the study has neither the design nor the sweep.
    """
    out: list[str] = []
    design = design_frame(df)
    if not design.empty:
        per = design.groupby("controller", sort=False)["success"].agg(["sum", "size"])
        runs = int(per["size"].max())
        holding = [str(c) for c, r in per.iterrows() if r["sum"] == r["size"]]
        losing = [
            f"{c} {int(r['sum'])}/{int(r['size'])}"
            + _failure_cause(design[design["controller"] == c])
            for c, r in per.iterrows()
            if r["sum"] < r["size"]
        ]
        drives = sorted(
            {float(b) for b in design["actuator_bandwidth"].astype(float) if math.isfinite(b)},
            reverse=True,
        )
        delays = sorted(set(design["delay_ms"].astype(float)))
        text = (
            f"Under a real drive and encoder ({_plants(design)}; a {_array_text(design)} of "
            f"delay {', '.join(format_number(d) for d in delays)} ms, a first-order drive of "
            f"{', '.join(format_number(b) for b in drives)} Hz or the ideal one, sensor noise, "
            f"{_friction_text(design)}, and {_encoder_text(design)}; {runs} runs a controller "
            f"from {count_words(_starts(design), 'start')}): "
        )
        text += (
            (join_words(holding) + " hold every run")
            if holding
            else "no controller holds every run"
        )
        if losing:
            text += "; " + "; ".join(losing)
        out.append(text + ".")
        effects = [e for e in factor_effects(design) if math.isfinite(e.ratio)]
        worst: dict[str, FactorEffect] = {}
        for e in effects:
            if e.controller not in worst or e.ratio > worst[e.controller].ratio:
                worst[e.controller] = e
        parts = [
            f"{c} {FACTORS[e.factor]} {e.level} {_ratio_text(e.ratio)}"
            for c, e in sorted(worst.items(), key=lambda item: -item[1].ratio)
        ]
        out.append(
            "The factor that degrades each controller's tracking most (median tail RMS over "
            "the held runs at its harshest level against its baseline; main effects of the "
            "array, descriptive): " + "; ".join(parts) + "."
        )
        chatter = _chatter(design).dropna(subset=["hf_real", "tv_ideal"])
        real_drives = [str(d) for d in dict.fromkeys(design["drive"]) if d != "ideal"]
        if len(chatter) >= 2:
            by_real = chatter.sort_values("hf_real")["controller"].tolist()
            by_ideal = chatter.sort_values("tv_ideal")["controller"].tolist()
            agreement = ""
            if len(chatter) >= 3:
                rho = spearmanr(chatter["hf_real"], chatter["tv_ideal"]).statistic
                agreement = (
                    f" (Spearman ρ between the two = {format_number(float(rho), 2)}, "
                    f"{len(chatter)} controllers)"
                )
            out.append(
                f"Chattering as a real drive delivers it (median power of the drive's output "
                f"above {format_number(cutoff_hz)} Hz over the {join_words(real_drives)} runs), "
                f"least first: {', '.join(by_real)}. With the ideal drive, by TV(u) of the held "
                f"command as the study's other findings measure it: {', '.join(by_ideal)}"
                f"{agreement}."
            )
    sweep = sweep_frame(df)
    if not sweep.empty:
        clauses = []
        for controller in dict.fromkeys(sweep["controller"]):
            for drive in dict.fromkeys(sweep["drive"]):
                mine = sweep[
                    (sweep["controller"] == controller)
                    & (sweep["drive"] == drive)
                    & sweep["success"].astype(bool)
                ].sort_values("Ts")
                if len(mine) < 2:
                    continue
                tv, hf = mine["u_tv"].astype(float), mine["u_hf_power"].astype(float)
                clauses.append(
                    f"{controller}, {drive} drive: TV(u) {format_number(tv.iloc[0])} to "
                    f"{format_number(tv.iloc[-1])} N, power above {format_number(cutoff_hz)} Hz "
                    f"{format_number(hf.iloc[0])} to {format_number(hf.iloc[-1])} N²"
                )
        periods = sorted(set(sweep["Ts"].astype(float)))
        out.append(
            f"Sample period Ts = {format_number(periods[0] * 1e3)} to "
            f"{format_number(periods[-1] * 1e3)} ms ({_sweep_setting(sweep)}; from the "
            "shortest period to the longest): " + "; ".join(clauses) + "."
        )
    return out
