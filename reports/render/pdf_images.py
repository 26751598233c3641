"""The report's figures handed to WeasyPrint without decoding and encoding them again.

A PNG goes into a PDF as its compressed pixel rows: the concatenated IDAT data of a
non-interlaced PNG, with ``/FlateDecode`` and PNG predictors (``/Predictor 15``). WeasyPrint
writes exactly that, but gets it by decoding the figure with Pillow and saving it as a PNG again
(:meth:`weasyprint.images.RasterImage.get_x_object`), tens of milliseconds a figure in the
serial PDF stage. The report's figures are already 8-bit RGB non-interlaced PNGs
(:func:`reports.render.figures.png_rgb`), so their IDAT data can go into the PDF as it is: the
same pixels, the PDF's image streams those of report.html's figures.

:func:`figure_images` replaces each such PNG ``data:`` URI of a document by a short URI and
builds the image WeasyPrint would make of it, as :class:`PassThroughPNG`; handed to WeasyPrint
as its image ``cache`` option (a dict of images by URI), it is used instead of fetching and
decoding each figure. A PNG of any other kind (palette, alpha, 16-bit, interlaced) is left in
the document as it was, to WeasyPrint.
"""

from __future__ import annotations

import base64
import hashlib
import io
import re
import struct
from typing import Any

from PIL import Image
from weasyprint.images import RasterImage

__all__ = ["FIGURE_SCHEME", "PassThroughPNG", "figure_images", "png_idat"]

_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_DATA_URI = re.compile(r'src="(data:image/png;base64,([A-Za-z0-9+/=]+))"')
_RGB = 2  # the IHDR colour type of truecolour without alpha


def png_idat(data: bytes) -> bytes | None:
    """The IDAT data of an 8-bit RGB non-interlaced PNG, concatenated; None for any other file.

    Parameters
    ----------
    data : bytes
        A PNG file.

    Returns
    -------
    bytes or None
        The zlib stream of the filtered pixel rows (what a PDF image with ``/FlateDecode`` and
        ``/Predictor 15`` holds); None if ``data`` is not a PNG, is damaged, or is not 8 bits
        per channel, RGB, without interlacing.
    """
    if not data.startswith(_SIGNATURE):
        return None
    chunks, position, header = [], len(_SIGNATURE), None
    while position + 8 <= len(data):
        (length,) = struct.unpack_from("!I", data, position)
        kind = data[position + 4 : position + 8]
        body = data[position + 8 : position + 8 + length]
        if len(body) != length:
            return None
        if kind == b"IHDR":
            header = body
        elif kind == b"IDAT":
            chunks.append(body)
        elif kind == b"IEND":
            break
        position += 12 + length  # length, type, data, CRC
    if header is None or len(header) != 13 or not chunks:
        return None
    depth, colour, _, _, interlace = header[8:13]
    if (depth, colour, interlace) != (8, _RGB, 0):
        return None
    return b"".join(chunks)


class PassThroughPNG(RasterImage):
    """WeasyPrint's image of a PNG whose IDAT data goes into the PDF unchanged.

    WeasyPrint's :meth:`~weasyprint.images.RasterImage.get_x_object` takes the PDF stream of an
    RGB image from ``_get_png_data(Image.open(image data))``, which saves the decoded pixels as
    a PNG again and keeps its IDAT data; here that data is read from the image's own file
    (:func:`png_idat`), which holds the same pixel rows. WeasyPrint's other paths (a reduced
    resolution, an alpha channel) call it with images made from the same file and so get the
    same answer; a file :func:`png_idat` does not take is encoded again as WeasyPrint does.

    Parameters
    ----------
    pillow_image : PIL.Image.Image
        The PNG opened (not decoded) by Pillow.
    image_id : str
        WeasyPrint's id of the image (the MD5 of its URI).
    image_data : bytes
        The PNG file.
    filename : str, optional
        The file it was read from (none for a figure of the report).
    cache : dict, optional
        WeasyPrint's image cache, where the image keeps its data.
    orientation : str or tuple, optional
        WeasyPrint's ``image-orientation`` (``"none"`` for the report's figures).
    options : dict, optional
        WeasyPrint's rendering options (default :data:`weasyprint.DEFAULT_OPTIONS`).
    """

    def _get_png_data(self, pillow_image: Image.Image) -> bytes:
        data = png_idat(self.image_data.data)
        size = (self.width, self.height)
        if data is None or pillow_image.mode != "RGB" or pillow_image.size != size:
            return bytes(RasterImage._get_png_data(pillow_image))
        return data


FIGURE_SCHEME = "report-figure"
"""The scheme of the URIs :func:`figure_images` gives the figures (no fetcher knows it: an image
of that scheme comes from the cache or not at all)."""


def figure_images(html: str) -> tuple[str, dict[str, Any]]:
    """``html`` with each 8-bit RGB PNG ``data:`` URI replaced by a short URI, and the images
    of those URIs for WeasyPrint's image cache.

    The HTML parser no longer reads the figures' megabytes of base64 text (a third of a
    second for the report), and each figure is decoded from base64 once, here.

    Parameters
    ----------
    html : str
        The document (its figures are ``<img src="data:image/png;base64,…">``).

    Returns
    -------
    html : str
        The document with ``src="report-figure:<MD5 of the PNG>"`` for each such figure
        (other images as they were; every figure as it was with a WeasyPrint whose
        ``RasterImage`` is built from other arguments than version 70's).
    cache : dict
        Each of those URIs → its :class:`PassThroughPNG` (its id the MD5 of its URI, as
        WeasyPrint names an image); to pass as the ``cache`` option of
        :meth:`weasyprint.HTML.render`, which keeps its own entries in the same dict.
    """
    cache: dict[str, Any] = {}

    def short(match: re.Match[str]) -> str:
        data = base64.b64decode(match.group(2))
        if png_idat(data) is None:
            return match.group(0)
        uri = f"{FIGURE_SCHEME}:{hashlib.md5(data, usedforsecurity=False).hexdigest()}"
        if uri not in cache:
            image_id = hashlib.md5(uri.encode(), usedforsecurity=False).hexdigest()
            try:
                cache[uri] = PassThroughPNG(
                    Image.open(io.BytesIO(data)), image_id, data, cache=cache, orientation="none"
                )
            except TypeError:  # a WeasyPrint whose RasterImage takes other arguments
                return match.group(0)
        return f'src="{uri}"'

    return _DATA_URI.sub(short, html), cache
