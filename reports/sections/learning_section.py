"""Report section "What the fuzzy systems learn": f̂ vs f, Ĝ vs G, and the width sweep.

Computed from simulations of the paper's §6 case (:mod:`reports.sections.learning`), independent of
the results folder: once per version of the code that makes them, then read back from a cache
(:mod:`reports.sections.learning_cache`).
"""

from __future__ import annotations

import functools
from collections.abc import Mapping

import numpy as np
import pandas as pd

from reports.render.figures import EmbeddedFigure, embed, new_figure, report_style
from reports.render.html import Paragraph, Section
from reports.render.tables import Table, format_number
from reports.sections.learning import Replay, afsmc, replay, width_sweep
from reports.sections.learning_cache import learning_data
from reports.sections.learning_compare import comparison_figure
from reports.sections.learning_study import learning_findings, learning_table

__all__ = ["learning_section"]

SCALES = (1.0, 1e4)


def _figure(runs: dict[float, Replay]) -> EmbeddedFigure:
    with report_style():
        fig = new_figure(4.2)
        axes = fig.subplots(2, 2, sharex=True)
        for col, (scale, r) in enumerate(runs.items()):
            ax = axes[0, col]
            ax.plot(r.t, r.f[:, 0], color="black", linewidth=0.8, label="f1 (true)")
            ax.plot(r.t, r.f_hat[:, 0], color="#1b6ac9", label="f̂1")
            ax.set_title(f"{scale:g} × paper gains", fontsize=8)
            ax.set_ylabel("f1 (rad/s²)")
            ax.legend(fontsize=6)
            ax = axes[1, col]
            ax.plot(r.t, r.G[:, 0, 0], color="black", linewidth=0.8, label="G11 (true)")
            ax.plot(r.t, r.G_hat[:, 0, 0], color="#1b6ac9", label="Ĝ11")
            ax.set_xlabel("t (s)")
            ax.set_ylabel("G11 (rad/(s²·N))")
            ax.legend(fontsize=6)
    return embed(
        fig,
        "learning-estimates",
        "What the fuzzy systems learn along the paper's case",
        "Nominal plant, q(0) = (0.2, 0.2) rad; f̂ = θᵀξ(x) (eq. 22), Ĝ = [w_ijᵀξ(x)] "
        "(eq. 23) replayed from the recorded run, against the plant's f and G.",
    )


def _compute() -> tuple[dict[float, Replay], list[dict[str, float]]]:
    """The replays at :data:`SCALES` and the width sweep (its code is the cache's key)."""
    return {s: replay(afsmc(adaptation_scale=s)) for s in SCALES}, width_sweep()


@functools.cache
def _computed() -> tuple[dict[float, Replay], list[dict[str, float]]]:
    # independent of any results folder and deterministic: computed once per code version
    return learning_data(SCALES, _compute)


def learning_section(studies: Mapping[str, pd.DataFrame] | None = None) -> Section:
    """The section (anchor ``learning``).

    Parameters
    ----------
    studies : mapping, optional
        Reference name ("exciting", "paper") → the table of that learning study
        (:mod:`reports.sections.learning_study`); without them the section shows the paper's case.

    Returns
    -------
    Section
        With the learning studies: the side-by-side figure, their tables and findings; then
        always the paper's case (figure, one paragraph per adaptation scale), the width-sweep
        table and its sentence.
    """
    section = Section("learning", "What the fuzzy systems learn")
    if studies:
        section.add(comparison_figure())
        for table in learning_table(studies):
            section.add(table)
        for paragraph in learning_findings(studies):
            section.add(paragraph)
    runs, rows = _computed()
    section.add(_figure(runs))
    for scale, r in runs.items():
        section.add(Paragraph(_scale_sentence(scale, r)))
    table_rows = [
        [
            format_number(r["sigma"]),
            format_number(r["m1_factor"]),
            format_number(r["scale"]),
            format_number(r["max_f_hat"]),
            f"{r['f_error']:.3f}",
            format_number(r["rms_on"]),
            format_number(r["rms_off"]),
        ]
        for r in rows
    ]
    section.add(
        Table(
            "table-width-sweep",
            "Membership width σ: does adaptation start to matter?",
            [
                "σ",
                "m1 factor",
                "adaptation_scale",
                "max |f̂|",
                "RMS(f − f̂)/RMS(f)",
                "tail RMS, adapting (rad)",
                "tail RMS, adaptation off (rad)",
            ],
            table_rows,
            note=f"Paper's case ({_duration(rows)}); the gains are scaled so that γ‖ξ‖² (‖ξ‖² "
            "averaged over the paper run's states) equals that of σ = 1 at "
            f"{' / '.join(sorted({format_number(r['reference_scale']) for r in rows}))} × the "
            "paper's gains. '–': the run failed.",
        )
    )
    section.add(Paragraph(_sweep_sentence(rows)))
    return section


def _duration(rows: list[dict[str, float]]) -> str:
    """``"20 s"``: the width sweep's run duration(s)."""
    return " / ".join(f"{format_number(t)} s" for t in sorted({r["T"] for r in rows}))


def _scale_sentence(scale: float, r: Replay) -> str:
    """What the fuzzy systems learn at one adaptation scale, from its replay."""
    rel = r.relative_error()
    return (
        f"{scale:g} × the paper's gains: max |f̂| = {format_number(np.abs(r.f_hat).max())} "
        f"against max |f| = {format_number(np.abs(r.f).max())} rad/s²; RMS(f − f̂)/RMS(f) = "
        f"{rel[0]:.4f} (f1), {rel[1]:.4f} (f2); RMS‖G − Ĝ‖/RMS‖G‖ = "
        f"{r.relative_gain_error():.3f}, while Ĝ moves from its start Ĝ₀ by RMS‖Ĝ − Ĝ₀‖/‖Ĝ₀‖ = "
        f"{format_number(r.gain_drift())}. The replay reproduces the run to "
        f"{format_number(r.max_replay_error)} in u and ‖θ − θ0‖."
    )


def _sweep_sentence(rows: list[dict[str, float]]) -> str:
    changes = []
    for r in rows:
        ok = np.isfinite(r["rms_on"]) and np.isfinite(r["rms_off"])
        changes.append(100 * (r["rms_on"] / r["rms_off"] - 1) if ok else float("nan"))
    explained = [100 * (1 - r["f_error"] ** 2) for r in rows]
    i = int(np.nanargmax(np.abs(changes))) if np.isfinite(changes).any() else 0
    j = int(np.argmax(explained))
    failed = sum(not np.isfinite(r["rms_on"]) for r in rows)
    text = (
        f"Width sweep ({len(rows)} runs with adaptation, each against the same width with "
        f"adaptation off): the largest change of the tail RMS that adaptation brings is "
        f"{changes[i]:+.1f} % (σ = {rows[i]['sigma']:g}, m1 × {rows[i]['m1_factor']:g}); f̂ "
        f"explains at most {explained[j]:.1f} % of the mean square of f (σ = "
        f"{rows[j]['sigma']:g}, m1 × {rows[j]['m1_factor']:g})."
    )
    if failed:
        text += f" {failed} adapting run(s) failed."
    if max(explained) < 50:
        text += (
            " Narrower fuzzy sets with matched gains do not make the fuzzy system learn f "
            f"within the {_duration(rows)} run."
        )
    return text.replace("-", "−")
