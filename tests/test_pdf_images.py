"""The PDF's figures: the PNGs' own pixel data goes into the PDF, not a second encoding of it."""

from __future__ import annotations

import base64
import io
import zlib
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from weasyprint.images import RasterImage

from reports.render.figures import new_figure, png_rgb, report_style
from reports.render.pdf import write_pdf
from reports.render.pdf_images import FIGURE_SCHEME, PassThroughPNG, figure_images, png_idat


def _figure_png() -> bytes:
    with report_style():
        fig = new_figure(2.0, 3.0)
        ax = fig.subplots()
        ax.plot([0, 1, 2], [0, 1, 0.5], color="tab:red")
    return png_rgb(fig)


def _png(mode: str, **options: object) -> bytes:
    image = Image.fromarray(np.full((6, 5, 4), 200, dtype=np.uint8), mode="RGBA").convert(mode)
    buffer = io.BytesIO()
    image.save(buffer, format="png", **options)
    return buffer.getvalue()


def _interlaced() -> bytes:
    """An RGB PNG whose header says Adam7 (Pillow writes none): the IHDR's last byte set."""
    png = bytearray(_png("RGB"))
    png[8 + 8 + 12] = 1  # signature, chunk length and type, then width, height, 4 bytes
    return bytes(png)


def _html(*pngs: bytes) -> str:
    images = "".join(
        f'<img src="data:image/png;base64,{base64.b64encode(png).decode("ascii")}">' for png in pngs
    )
    return f"<!DOCTYPE html><html><body>{images}</body></html>"


def _images(cache: dict[str, object]) -> list[PassThroughPNG]:
    """The images of a cache (WeasyPrint keeps their data in the same dict)."""
    return [value for value in cache.values() if isinstance(value, PassThroughPNG)]


def test_idat_holds_the_filtered_rows_of_an_rgb_png() -> None:
    png = _figure_png()
    width, height = Image.open(io.BytesIO(png)).size
    rows = zlib.decompress(png_idat(png) or b"")
    assert len(rows) == height * (1 + 3 * width)  # one filter byte per row, 3 bytes a pixel


@pytest.mark.parametrize(
    "png",
    [
        _png("RGBA"),
        _png("P"),
        _png("L"),
        _interlaced(),
        b"GIF89a",
        _png("RGB")[:40],  # cut short
    ],
    ids=["rgba", "palette", "grey", "interlaced", "not-png", "truncated"],
)
def test_other_files_are_left_to_weasyprint(png: bytes) -> None:
    assert png_idat(png) is None
    html = _html(png)
    printed, cache = figure_images(html)
    assert printed == html
    assert _images(cache) == []


def test_cache_holds_each_rgb_figure_once() -> None:
    png = _figure_png()
    printed, cache = figure_images(_html(png, png, _png("RGBA")))
    (image,) = _images(cache)
    (uri,) = (key for key, value in cache.items() if value is image)
    assert uri.startswith(f"{FIGURE_SCHEME}:")
    assert printed.count(f'src="{uri}"') == 2
    assert printed.count('src="data:image/png;base64,') == 1  # the RGBA image, as it was
    assert (image.width, image.height) == Image.open(io.BytesIO(png)).size


def _count_encodings(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """Count WeasyPrint's own re-encodings of an image (RasterImage._get_png_data)."""
    calls: list[int] = []
    encode = RasterImage._get_png_data

    def counted(pillow_image: Image.Image) -> bytes:
        calls.append(1)
        return bytes(encode(pillow_image))

    monkeypatch.setattr(RasterImage, "_get_png_data", staticmethod(counted))
    return calls


def test_pdf_holds_the_figure_data_without_encoding_it_again(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    png = _figure_png()
    calls = _count_encodings(monkeypatch)
    assert write_pdf(_html(png), tmp_path / "figure.pdf") == 1
    assert calls == []
    assert (png_idat(png) or b"") in (tmp_path / "figure.pdf").read_bytes()


def test_an_rgba_figure_is_still_encoded_by_weasyprint(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    calls = _count_encodings(monkeypatch)
    assert write_pdf(_html(_figure_png(), _png("RGBA")), tmp_path / "mixed.pdf") == 1
    assert len(calls) == 2  # the RGBA image and its alpha mask; the RGB figure passes through


def test_a_weasyprint_with_another_image_class_gets_the_document_as_it_was(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    def other_arguments(self: PassThroughPNG, *args: object, **kwargs: object) -> None:
        raise TypeError("unexpected keyword argument 'orientation'")

    monkeypatch.setattr(PassThroughPNG, "__init__", other_arguments)
    html = _html(_figure_png())
    assert figure_images(html) == (html, {})
