"""The report's PDF: the very HTML of ``report.html``, laid out by WeasyPrint.

WeasyPrint reports unsupported CSS and fonts through the ``weasyprint`` logger, not the
warnings module; :func:`layout_pdf` and :func:`write_pdf` keep those messages at ERROR while
they run so that a routine build prints nothing.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from weasyprint.document import Document

__all__ = ["layout_pdf", "save_pdf", "write_pdf"]


@contextmanager
def _quiet() -> Iterator[None]:
    loggers = [logging.getLogger(name) for name in ("weasyprint", "fontTools")]
    levels = [logger.level for logger in loggers]
    for logger in loggers:
        logger.setLevel(logging.ERROR)
    try:
        yield
    finally:
        for logger, level in zip(loggers, levels, strict=True):
            logger.setLevel(level)


def layout_pdf(html: str, base_url: str | Path | None = None) -> Document:
    """Lay out ``html`` on A4 pages, its PNG figures passed through to the PDF as they are
    (:mod:`reports.render.pdf_images`).

    Parameters
    ----------
    html : str
        A complete HTML document (the report; its figures are ``data:`` URIs).
    base_url : str or Path, optional
        Base for relative links (none are needed by the report).

    Returns
    -------
    weasyprint.document.Document
        The laid-out pages, ``document.pages`` (:mod:`reports.render.page_checks` inspects them).
    """
    import weasyprint

    from reports.render.pdf_images import figure_images

    printed, cache = figure_images(html)
    with _quiet():
        return weasyprint.HTML(
            string=printed, base_url=str(base_url) if base_url is not None else None
        ).render(cache=cache)


def save_pdf(document: Document, path: str | Path) -> int:
    """Write the pages laid out by :func:`layout_pdf` as a PDF file.

    Parameters
    ----------
    document : weasyprint.document.Document
        The laid-out document.
    path : str or Path
        Output file.

    Returns
    -------
    int
        Number of pages written.
    """
    with _quiet():
        document.write_pdf(str(path))
    return len(document.pages)


def write_pdf(
    html: str,
    path: str | Path,
    base_url: str | Path | None = None,
    *,
    on_layout: Callable[[], None] | None = None,
) -> int:
    """Lay out ``html`` on A4 pages (:func:`layout_pdf`) and write the PDF (:func:`save_pdf`).

    Parameters
    ----------
    html : str
        A complete HTML document (the report; its figures are ``data:`` URIs).
    path : str or Path
        Output file.
    base_url : str or Path, optional
        Base for relative links (none are needed by the report).
    on_layout : callable, optional
        Called once the pages are laid out, before they are written (the report times the
        two stages, :mod:`reports.assemble.timing`).

    Returns
    -------
    int
        Number of pages written.
    """
    document = layout_pdf(html, base_url)
    if on_layout is not None:
        on_layout()
    return save_pdf(document, path)
