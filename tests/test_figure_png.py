"""The report's embedded PNGs: RGB pixels equal to matplotlib's own PNG of the figure."""

from __future__ import annotations

import io

import numpy as np
import pytest
from PIL import Image

from reports.render.figures import new_figure, png_rgb, report_style
from reports.render.pdf_images import png_idat


@pytest.mark.parametrize(("width", "height"), [(6.0, 3.0), (7.0, 4.2), (7.3, 2.9), (3.33, 5.07)])
def test_png_rgb_is_savefig_without_alpha(width: float, height: float) -> None:
    with report_style():
        fig = new_figure(height)
        fig.set_size_inches(width, height)
        ax = fig.subplots()
        ax.plot([0, 1, 2], [0, 1, 0.5], color="tab:red")
        ax.set_title("a title")
    ours = Image.open(io.BytesIO(png_rgb(fig)))
    reference = io.BytesIO()
    with report_style():
        fig.savefig(reference, format="png", dpi=150, facecolor="white")
    theirs = Image.open(reference)
    assert ours.mode == "RGB"
    assert ours.size == theirs.size
    rgba = np.asarray(theirs.convert("RGBA"))
    assert np.all(rgba[..., 3] == 255)  # opaque everywhere: dropping alpha loses nothing
    assert np.array_equal(np.asarray(ours), rgba[..., :3])


def test_png_rgb_is_compressed_at_a_fast_zlib_level() -> None:
    with report_style():
        fig = new_figure(2.0, 3.0)
        fig.subplots().plot([0, 1], [1, 0])
    idat = png_idat(png_rgb(fig))
    assert idat is not None
    # the zlib header's FLEVEL: 1 ("fast") for levels 2 to 5, 2 (default) for Pillow's 6
    assert idat[1] >> 6 == 1
