"""reports.render.figures.save_figure: each format's suffix is appended to the stem."""

from __future__ import annotations

from pathlib import Path

import pytest

from reports.render.figures import new_figure, save_figure


@pytest.mark.parametrize("stem", ["fig4_q1_tracking", "fig4.q1", "sweep Ts=0.5.ms"])
def test_every_format_is_written_next_to_the_whole_stem(tmp_path: Path, stem: str) -> None:
    fig = new_figure(2.0)
    fig.subplots().plot([0, 1], [1, 0])
    written = save_figure(fig, tmp_path / stem)
    assert written == [tmp_path / f"{stem}.png", tmp_path / f"{stem}.svg"]
    assert sorted(path.name for path in tmp_path.iterdir()) == [f"{stem}.png", f"{stem}.svg"]
    assert written[0].read_bytes().startswith(b"\x89PNG")
