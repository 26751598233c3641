"""The paper's Fig. 4–7 of the §6 case, written as files (PNG and SVG).

:func:`write_paper_figures` draws Fig. 4 and 5 (tracking,
:func:`reports.sections.tracking.draw_tracking`) and Fig. 6 and 7 (phase planes,
:func:`reports.sections.tracking.draw_phase`) from the time series of
:func:`study.run.paper.write_paper_data`, in the report's style
(:func:`reports.render.figures.save_figure`).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import pandas as pd

from reports.render.figures import save_figure
from reports.sections.tracking import draw_phase, draw_tracking

__all__ = ["PAPER_FIGURES", "write_paper_figures"]

PAPER_FIGURES = (
    ("fig4_q1_tracking", draw_tracking, 1),
    ("fig5_q2_tracking", draw_tracking, 2),
    ("fig6_e1_phase", draw_phase, 1),
    ("fig7_e2_phase", draw_phase, 2),
)
"""File stem, drawing function and axis of the paper's Fig. 4, 5, 6 and 7."""


def write_paper_figures(series: Mapping[str, pd.DataFrame], out: str | Path) -> list[Path]:
    """Draw Fig. 4–7 of the §6 case into ``out``.

    Parameters
    ----------
    series : mapping
        Controller name → time series (:meth:`study.sim.result.SimulationResult.to_pandas`).
    out : str or Path
        An existing folder.

    Returns
    -------
    list of Path
        The files written, ``<stem>.png`` and ``<stem>.svg`` for each stem of
        :data:`PAPER_FIGURES`.
    """
    written: list[Path] = []
    for stem, draw, axis in PAPER_FIGURES:
        written += save_figure(draw(series, axis), Path(out) / stem)
    return written
