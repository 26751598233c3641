"""The report's PDF: the very HTML of ``report.html``, laid out by WeasyPrint.

WeasyPrint reports unsupported CSS and fonts through the ``weasyprint`` logger, not the
warnings module; :func:`write_pdf` keeps those messages at ERROR while it runs so that a
routine build prints nothing.
"""

from __future__ import annotations

import logging
from pathlib import Path

__all__ = ["write_pdf"]


def write_pdf(html: str, path: str | Path, base_url: str | Path | None = None) -> int:
    """Lay out ``html`` on A4 pages and write the PDF.

    Parameters
    ----------
    html : str
        A complete HTML document (the report; its figures are ``data:`` URIs).
    path : str or Path
        Output file.
    base_url : str or Path, optional
        Base for relative links (none are needed by the report).

    Returns
    -------
    int
        Number of pages written.
    """
    import weasyprint

    loggers = [logging.getLogger(name) for name in ("weasyprint", "fontTools")]
    levels = [logger.level for logger in loggers]
    for logger in loggers:
        logger.setLevel(logging.ERROR)
    try:
        document = weasyprint.HTML(
            string=html, base_url=str(base_url) if base_url is not None else None
        ).render()
        document.write_pdf(str(path))
    finally:
        for logger, level in zip(loggers, levels, strict=True):
            logger.setLevel(level)
    return len(document.pages)
