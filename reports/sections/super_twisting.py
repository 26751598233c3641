"""Report blocks "Super-twisting: certificate, visited box and sample period".

Two parts, both computed from simulations independent of any results folder (deterministic:
once per process, :func:`functools.cache`, and kept on disk once per version of the code,
:mod:`reports.data.computed_cache`). With the defaults that is 109 runs of 20 s: the 36 noise-free
sta-smc scenarios of :func:`~reports.sections.sta_visited.box_scenarios` once per gain rule (72),
the 36 of the Ts sweep (:data:`~reports.sections.sta_sweep.SWEEP_CONTROLLERS` ×
:data:`~reports.sections.sta_sweep.SWEEP_PLANTS` × :data:`~reports.sections.sta_sweep.SWEEP_TS`)
and one paper-case run for the variation of the STA's terms:

* whether the sta-smc gains satisfy Levant's condition and the Moreno–Osorio certificate
  (:mod:`baselines.sta_lyapunov`) on the box they were designed over and on the box the
  closed loop visits (:mod:`reports.sections.sta_visited`), for the bundled "levant" gains and the
  "moreno-osorio" rule;
* a sweep of Ts (:mod:`reports.sections.sta_sweep`): tail RMS and chattering measures of the
  controllers of :data:`~reports.sections.sta_sweep.SWEEP_CONTROLLERS` (sta-smc with both gain
  rules, and smc-boundary; the AFSMC is left out on purpose, see there), with the log–log slopes
  the sentences report.

Every number in the sentences is computed here from those runs.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Sequence
from typing import Any

import numpy as np

from afsmc.registry import make_controller
from baselines.super_twisting import DESIGN_BOX, MO_BOX, STAParameters, SuperTwisting
from reports.data.computed_cache import cached_numbers, computed_key
from reports.render.figures import EmbeddedFigure, embed, new_figure, report_style
from reports.render.html import Block, Paragraph
from reports.render.tables import Table, format_number
from reports.sections.sta_sweep import (
    CUTOFF_HZ,
    SWEEP_CONTROLLERS,
    loglog_slope,
    sta_term_variation,
    ts_sweep,
)
from reports.sections.sta_visited import Box, BoxCheck, check_box, visited_boxes
from reports.style import controller_style
from study.sim.simulator import SimulationSettings, simulate

__all__ = ["STA_LABELS", "certificate_checks", "super_twisting_blocks"]

STA_LABELS = {"levant": "sta-smc (Levant gains)", "moreno-osorio": "sta-smc (Moreno–Osorio gains)"}
"""Gain rule → the label of its rows."""

_BOX_NAMES = {
    "design": "design box (assumed)",
    "paper": "visited, whole run, q(0) = (0.2, 0.2)",
    "run": "visited, whole run",
    "tail": "visited, tail t ≥ T/2",
}


def _gains(rule: str) -> tuple[float, float]:
    """Output 1's (k1, k2) of the rule (both outputs get the same)."""
    params = STAParameters(gains=rule)
    assert params.k1 is not None
    assert params.k2 is not None
    return params.k1[0], params.k2[0]


def certificate_checks() -> list[tuple[str, tuple[float, float], str, BoxCheck]]:
    """(rule, (k1, k2), box name, check) for both gain rules over their boxes.

    Boxes: the one each rule's gains were computed over, and the visited ones of
    :func:`~reports.sections.sta_visited.visited_boxes` rounded up to two significant digits (the
    paper's start only for the Levant gains).

    Returns
    -------
    list of tuple
        One ``(rule, (k1, k2), box name, check)`` per rule and box: the rule (``"levant"``,
        ``"moreno-osorio"``), output 1's gains, the box's name (``"design"``, ``"paper"``,
        ``"run"``, ``"tail"``) and the :class:`~reports.sections.sta_visited.BoxCheck` over it.

    Raises
    ------
    ValueError
        If a run of the visited boxes fails (:func:`~reports.sections.sta_visited.visited_boxes`).
    """
    assumed = {"levant": Box(*DESIGN_BOX), "moreno-osorio": Box(*MO_BOX)}
    out: list[tuple[str, tuple[float, float], str, BoxCheck]] = []
    for rule in ("levant", "moreno-osorio"):
        k1, k2 = _gains(rule)
        boxes = {"design": assumed[rule], **visited_boxes(rule)}
        for name in ("design", "paper", "run", "tail"):
            if (name == "paper" and rule != "levant") or name not in boxes:
                continue
            box = boxes[name] if name == "design" else boxes[name].rounded_up()
            out.append((rule, (k1, k2), name, check_box(k1, k2, box)))
    return out


def _compute() -> dict[str, Any]:
    checks = certificate_checks()
    rows = ts_sweep()
    result = simulate(SuperTwisting(), settings=SimulationSettings())
    root, nu = sta_term_variation(result, *_gains("levant"))
    flips = float(np.mean(np.diff(np.sign(result.sliding[result.time >= 10.0, 0])) != 0))
    return {
        "checks": [
            [rule, list(gains), name, dataclasses.asdict(check)]
            for rule, gains, name, check in checks
        ],
        "rows": rows,
        "terms": [root, nu, flips],
    }


def _key() -> str:
    """The cache key of :func:`_compute`'s numbers: the controllers' module closures, the
    sections that make them and every module :func:`_compute` reaches (the simulator's among
    them: a key without it kept the cached sweep when the simulator changed)."""
    return computed_key(
        [SuperTwisting(), make_controller("smc-boundary")],
        [
            "reports.sections.sta_sweep",
            "reports.sections.sta_visited",
            "baselines.sta_lyapunov",
            __name__,
        ],
        {"version": 1},
        functions=[_compute],
    )


@functools.cache
def _computed() -> tuple[
    list[tuple[str, tuple[float, float], str, BoxCheck]],
    list[dict[str, Any]],
    tuple[float, float, float],
]:
    """The certificate checks, the sweep's rows and the STA terms' variation: computed, or
    read back from :mod:`reports.data.computed_cache` when the code that makes them is unchanged."""
    value = cached_numbers("super-twisting", _key(), _compute)
    checks = []
    for rule, gains, name, check in value["checks"]:
        box = Box(**check.pop("box"))
        checks.append(
            (str(rule), (float(gains[0]), float(gains[1])), str(name), BoxCheck(box, **check))
        )
    root, nu, flips = value["terms"]
    return checks, list(value["rows"]), (float(root), float(nu), float(flips))


def _yes(holds: bool) -> str:
    return "holds" if holds else "fails"


def _certificate_table(checks: Sequence[tuple[str, tuple[float, float], str, BoxCheck]]) -> Table:
    rows: list[list[str]] = []
    groups: list[int] = []
    last = ""
    for rule, (k1, k2), name, c in checks:
        if rule != last:
            groups.append(len(rows))
            last = rule
        rows.append(
            [
                f"{rule} (k1 = {format_number(k1)}, k2 = {format_number(k2)})",
                _BOX_NAMES[name],
                format_number(c.box.q),
                format_number(c.box.qdot),
                format_number(c.box.qddot),
                format_number(c.L),
                format_number(1 - c.beta),
                f"{format_number(c.levant_limit)}: {_yes(c.levant_holds)}",
                f"{format_number(c.mo_limit)}: {_yes(c.mo_holds)}",
            ]
        )
    return Table(
        "table-sta-certificate",
        "sta-smc: Levant's condition and the Moreno–Osorio certificate, per box",
        [
            "gains",
            "box",
            "|q| ≤ (rad)",
            "|q̇| ≤ (rad/s)",
            "|q̈| ≤ (rad/s²)",
            "L over the box (rad/s³)",
            "Γm",
            "Levant: largest L",
            "Moreno–Osorio: L*",
        ],
        rows,
        note="L bounds |δ̇_i| over the box and the family m1 × 0.5 … 2 "
        "(baselines.super_twisting.perturbation_rate_bound); Γm = 1 − β over the box. A "
        "condition holds when L is below the largest L it accepts for the gains. Visited boxes "
        "are the maxima over the sta-smc runs of the default study's masses 0.5, 1, 2, "
        "disturbances none, step, sinusoid, impulse and q(0) = (0.2, 0.2), (0.4, −0.4), "
        "(0.6, −0.6), rounded up to two significant digits; q̈ is the mean over a sample.",
        group_rows=groups,
    )


def _certificate_sentences(checks: Sequence[tuple[str, tuple[float, float], str, BoxCheck]]) -> str:
    parts = []
    for rule in dict.fromkeys(r for r, *_ in checks):
        mine = [(name, c) for r, _, name, c in checks if r == rule]
        for label, attr, limit in (
            ("Levant's condition", "levant_holds", "levant_limit"),
            ("the Moreno–Osorio certificate", "mo_holds", "mo_limit"),
        ):
            held = [name for name, c in mine if getattr(c, attr)]
            failed = [(name, c) for name, c in mine if not getattr(c, attr)]
            text = f"With the {rule} gains, {label} "
            text += (
                f"holds on {', '.join(_BOX_NAMES[n] for n in held)}" if held else "holds on no box"
            )
            if failed:
                text += "; it fails on " + ", ".join(
                    f"{_BOX_NAMES[n]} (L = {format_number(c.L)} ≥ "
                    f"{format_number(getattr(c, limit))})"
                    for n, c in failed
                )
            parts.append(text + ".")
    return " ".join(parts)


def _series(
    rows: Sequence[dict[str, Any]], controller: str, scenario: str, key: str
) -> list[float]:
    return [r[key] for r in rows if r["controller"] == controller and r["scenario"] == scenario]


def _sweep_table(rows: Sequence[dict[str, Any]]) -> Table:
    body: list[list[str]] = []
    groups: list[int] = []
    last = ""
    for r in rows:
        if r["controller"] != last:
            groups.append(len(body))
            last = r["controller"]
        body.append(
            [
                r["controller"],
                r["scenario"],
                format_number(1e3 * r["Ts"]),
                format_number(r["rms_tail"]),
                format_number(r["u_tv"]),
                format_number(r["du_rms"]),
                format_number(r["hf_rms"]),
                format_number(r["period2"]),
                format_number(r["s_flips"], 2),
            ]
        )
    return Table(
        "table-sta-ts-sweep",
        "Sample period: tail RMS and chattering, paper's case",
        [
            "controller",
            "plant",
            "Ts (ms)",
            "tail RMS (rad)",
            "TV(u) (N)",
            "RMS du/dt, tail (N/s)",
            f"RMS of u above {CUTOFF_HZ:g} Hz (N)",
            "period-2 amplitude of u (N)",
            "share of samples s1 changes sign",
        ],
        body,
        note="20 s, q(0) = (0.2, 0.2), no disturbance, one RK4 step per sample; tail t ≥ 10 s. "
        "du/dt = Δu / Ts per sample; the RMS above the cut-off is from the Hann-windowed "
        "periodogram of the full-rate u (max over u1, u2); the period-2 amplitude is "
        "max_i |mean_k (−1)^k (u_i,k − ū_i)|. '–': the run failed.",
        group_rows=groups,
        in_pdf=False,  # the figure and the sentences below carry it in the PDF
    )


def _figure(rows: Sequence[dict[str, Any]]) -> EmbeddedFigure:
    panels = (
        ("rms_tail", "tail RMS (rad)"),
        ("u_tv", "TV(u) (N)"),
        ("hf_rms", f"RMS of u above {CUTOFF_HZ:g} Hz (N)"),
        ("period2", "period-2 amplitude (N)"),
    )
    with report_style():
        fig = new_figure(4.4)
        axes = fig.subplots(2, 2, sharex=True).ravel()
        for ax, (key, title) in zip(axes, panels, strict=True):
            for label in SWEEP_CONTROLLERS:
                y = np.array(_series(rows, label, "nominal", key), dtype=float)
                ts = 1e3 * np.array(_series(rows, label, "nominal", "Ts"), dtype=float)
                ok = np.isfinite(y) & (y > 0)
                style = controller_style("sta-smc" if label.startswith("sta-smc") else label)
                dashed = "Moreno" in label
                ax.loglog(
                    ts[ok],
                    y[ok],
                    marker="o",
                    markersize=3,
                    color=style["color"],
                    linestyle="--" if dashed else "-",
                    label=label,
                )
            ax.set_title(title)
        for ax in axes[2:]:
            ax.set_xlabel("Ts (ms)")
        handles, names = axes[0].get_legend_handles_labels()
        fig.legend(handles, names, loc="outside lower center", ncols=2)
    return embed(
        fig,
        "sta-ts-sweep",
        "Sample period: tail RMS and chattering (nominal plant)",
        "Log–log against Ts; the runs of the sample-period table, nominal plant only. A "
        "panel leaves out a controller whose value is 0 or whose run failed.",
    )


def _scaling_sentence(rows: Sequence[dict[str, Any]]) -> str:
    parts = []
    scenarios = list(dict.fromkeys(r["scenario"] for r in rows))
    for label in SWEEP_CONTROLLERS:
        for scenario in scenarios:
            ts = _series(rows, label, scenario, "Ts")
            if not ts:
                continue
            tv = np.array(_series(rows, label, scenario, "u_tv"), dtype=float)
            du = np.array(_series(rows, label, scenario, "du_rms"), dtype=float)
            if not np.all(np.isfinite(tv)):
                parts.append(f"{label}, {scenario}: a run fails, no slope.")
                continue
            slope = {
                key: loglog_slope(ts, _series(rows, label, scenario, key))
                for key in ("rms_tail", "period2", "hf_rms")
            }
            parts.append(
                f"{label}, {scenario}: tail RMS ∝ Ts^{slope['rms_tail']:.2f}, period-2 "
                f"amplitude ∝ Ts^{slope['period2']:.2f}, RMS above {CUTOFF_HZ:g} Hz ∝ "
                f"Ts^{slope['hf_rms']:.2f}; TV(u) and RMS du/dt change by factors "
                f"{tv.max() / tv.min():.2f} and {du.max() / du.min():.2f} over Ts = "
                f"{1e3 * min(ts):g}–{1e3 * max(ts):g} ms."
            )
    return " ".join(parts).replace("^-", "^−")


def _tv_sentence(rows: Sequence[dict[str, Any]], terms: tuple[float, float, float]) -> str:
    root, nu, flips = terms
    label = STA_LABELS["levant"]
    tv = np.array(_series(rows, label, "nominal", "u_tv"), dtype=float)
    amp = _series(rows, label, "nominal", "period2")
    ts = _series(rows, label, "nominal", "Ts")
    text = (
        f"Where TV(u) of sta-smc comes from (nominal tail, Ts = 1 ms): s1 changes sign at "
        f"{100 * flips:.0f} % of the samples, and the tail TV of k1 |s1|^½ sgn s1 is "
        f"{root / nu:.1f} times that of ν1 (k2 Ts per sample). "
    )
    if np.all(np.isfinite(tv)) and tv.max() / tv.min() < 1.5:
        text += (
            f"TV(u) stays within a factor {tv.max() / tv.min():.2f} across the sweep while the "
            f"period-2 amplitude goes as Ts^{loglog_slope(ts, amp):.2f}: the cycle's amplitude "
            "scales with Ts and its rate with 1/Ts, so TV(u) and the slew rate at the sample "
            "rate count the cycle but do not measure how large it is; the amplitude and the "
            "power above the cut-off do."
        )
    else:
        text += (
            f"TV(u) changes by a factor {tv.max() / tv.min():.2f} across the sweep and the "
            f"period-2 amplitude goes as Ts^{loglog_slope(ts, amp):.2f}."
        )
    return text.replace("^-", "^−")


def super_twisting_blocks() -> list[Block]:
    """The blocks: certificate table and sentences, the Ts-sweep table, figure and sentences.

    Returns
    -------
    list of Block
        Computed once per process (module docstring).
    """
    checks, rows, terms = _computed()
    levant_design = next(c for r, _, n, c in checks if r == "levant" and n == "design")
    k1, k2 = next(g for r, g, n, _ in checks if r == "levant")
    intro = (
        "Moreno and Osorio's quadratic V = ζᵀPζ, ζ = (|s|^½ sgn s, w), certifies the "
        "super-twisting loop ṡ = −k1|s|^½ sgn s + w, ẇ = −k2 sgn s + δ̇ with |δ̇| ≤ L if and "
        "only if L < L* = k2 (k1² ≥ 4 k2) or k1 (k2/2 − k1²/16)^½ (k1² < 4 k2), gains taken "
        "times Γm (baselines.sta_lyapunov). For the bundled gains (k1 = "
        f"{format_number(k1)}, k2 = {format_number(k2)}) L* = "
        f"{format_number(levant_design.mo_limit)} and Levant's condition accepts L up to "
        f"{format_number(levant_design.levant_limit)}, against L = "
        f"{format_number(levant_design.L)} on the design box."
    )
    return [
        Paragraph(intro),
        _certificate_table(checks),
        Paragraph(_certificate_sentences(checks)),
        _sweep_table(rows),
        _figure(rows),
        Paragraph(_scaling_sentence(rows)),
        Paragraph(_tv_sentence(rows, terms)),
    ]
