"""``afsmc-study paper``: the paper's §6 case, Fig. 4–7 and a metrics table.

§6: the nominal pendulum (m0 = 1 kg, m1 = 0.5 kg, l = 0.5 m), q(0) = (0.2, 0.2) rad,
q̇(0) = 0, the printed reference q_d1 = (π/15) sin t, q_d2 = (π/10) cos t, 20 s, the
controller at Ts = 1 ms. Every registered controller runs the same case and is overlaid.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import pandas as pd

from afsmc.plant import NOMINAL
from afsmc.registry import available_controllers, make_controller
from study.metrics import METRIC_COLUMNS, compute_metrics
from study.provenance import provenance
from study.reference import PAPER_REFERENCE
from study.result import SimulationResult
from study.simulator import SimulationSettings, simulate

__all__ = ["PAPER_X0", "configure", "execute", "run_paper_case"]

PAPER_X0 = (0.2, 0.2, 0.0, 0.0)
"""Initial state of §6: q(0) = (0.2, 0.2) rad, q̇(0) = 0."""

_FIRST = (
    "controller",
    "success",
    "rms_tail_q1",
    "rms_tail_q2",
    "max_abs_err_tail",
    "u_peak",
    "u_tv",
    "u_energy",
)


def run_paper_case(
    controllers: list[str] | None = None, T: float = 20.0, Ts: float = 1e-3
) -> dict[str, SimulationResult]:
    """Run §6 for each controller (default: every registered one, AFSMC first).

    Parameters
    ----------
    controllers : list of str, optional
        Registered controller names.
    T, Ts : float
        Duration and sample period, s.

    Returns
    -------
    dict
        Controller name → result.
    """
    names = controllers or ["afsmc"] + [n for n in available_controllers() if n != "afsmc"]
    settings = SimulationSettings(T=T, Ts=Ts)
    return {
        name: simulate(
            make_controller(name), NOMINAL, PAPER_X0, settings=settings, reference=PAPER_REFERENCE
        )
        for name in names
    }


def configure(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``afsmc-study paper``."""
    parser.add_argument("--out", default="results/paper", help="output folder (results/paper)")
    parser.add_argument("--T", type=float, default=20.0, help="duration, s (20)")
    parser.add_argument("--Ts", type=float, default=1e-3, help="sample period, s (0.001)")
    parser.add_argument(
        "--controllers",
        default=None,
        help="comma-separated registered names (default: all registered controllers)",
    )


def execute(args: argparse.Namespace) -> int:
    """Run §6, write Fig. 4–7 (PNG, SVG), metrics.csv, timeseries.parquet, manifest.json."""
    from reports.figures import save_figure  # the figures are the reports package's
    from reports.tracking import draw_phase, draw_tracking

    names = args.controllers.split(",") if args.controllers else None
    results = run_paper_case(names, T=args.T, Ts=args.Ts)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = [{"controller": name, **compute_metrics(r)} for name, r in results.items()]
    table = pd.DataFrame(rows)[list(_FIRST) + [c for c in METRIC_COLUMNS if c not in _FIRST]]
    table.to_csv(out / "metrics.csv", index=False)
    series = {name: r.to_pandas() for name, r in results.items()}
    frames = [df.assign(controller=name) for name, df in series.items()]
    pd.concat(frames, ignore_index=True).to_parquet(out / "timeseries.parquet")
    written = []
    for draw, axis, stem in (  # the paper's Fig. 4, 5, 6, 7
        (draw_tracking, 1, "fig4_q1_tracking"),
        (draw_tracking, 2, "fig5_q2_tracking"),
        (draw_phase, 1, "fig6_e1_phase"),
        (draw_phase, 2, "fig7_e2_phase"),
    ):
        written += save_figure(draw(series, axis), out / stem)
    manifest: dict[str, Any] = {
        "case": "paper §6",
        "T": args.T,
        "Ts": args.Ts,
        "x0": list(PAPER_X0),
        "plant": vars(NOMINAL),
        "reference": vars(PAPER_REFERENCE),
        "controllers": {name: make_controller(name).describe() for name in results},
        **provenance(),
    }
    (out / "manifest.json").write_text(json.dumps(manifest, indent=2, default=str) + "\n")
    with pd.option_context("display.width", 120, "display.float_format", "{:.3g}".format):
        print(table[list(_FIRST)].to_string(index=False))
    for r in results.values():
        if not r.success:
            print(f"{r.meta['controller']}: {r.message}")
    print(f"wrote {len(written)} figures, metrics.csv, timeseries.parquet, manifest.json to {out}")
    return 0
