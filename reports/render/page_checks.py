"""Layout checks of a laid-out PDF: figures inside their page, no page left blank.

:func:`page_problems` walks the boxes WeasyPrint laid out on each page (``document.pages``
of :func:`reports.render.pdf.layout_pdf`): an image whose box leaves the page's content area is cut
at the page's edge or printed under its footer, and a page that holds nothing but headings
is the blank page left before a figure too tall to follow its heading.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

__all__ = ["PageProblem", "page_images", "page_problems"]

_HEADINGS = frozenset({"h1", "h2", "h3", "h4", "h5", "h6"})


@dataclass(frozen=True)
class PageProblem:
    """A layout fault on one page.

    Attributes
    ----------
    page : int
        Page number, from 1.
    what : str
        What is wrong ("image … leaves the content area by … px at the bottom", "blank").
    """

    page: int
    what: str

    def __str__(self) -> str:
        return f"page {self.page}: {self.what}"


def _walk(box: Any, inside: tuple[str, ...] = ()) -> Iterator[tuple[Any, tuple[str, ...]]]:
    """Every box below ``box`` with the element tags of its ancestors (margin boxes left out)."""
    for child in getattr(box, "children", ()):
        if type(child).__name__ == "MarginBox":
            continue
        tag = getattr(child, "element_tag", None)
        chain = (*inside, tag) if tag else inside
        yield child, chain
        yield from _walk(child, chain)


def _is_image(box: Any) -> bool:
    return type(box).__name__ in ("InlineReplacedBox", "BlockReplacedBox")


def _is_text(box: Any) -> bool:
    return type(box).__name__ == "TextBox" and bool(str(getattr(box, "text", "")).strip())


def page_images(page: Any) -> list[Any]:
    """The image boxes laid out on ``page`` (a page of ``document.pages``), in order.

    Parameters
    ----------
    page : weasyprint.document.Page
        A page of a laid-out document (:func:`reports.render.pdf.layout_pdf`).

    Returns
    -------
    list
        WeasyPrint's replaced boxes (``InlineReplacedBox``, ``BlockReplacedBox``) of the
        page, margin boxes left out, in document order.
    """
    return [box for box, _ in _walk(page._page_box) if _is_image(box)]


def _image_name(box: Any) -> str:
    element = getattr(box, "element", None)
    alt = element.get("alt") if element is not None else None
    return f'image "{alt}"' if alt else "an image"


def page_problems(document: Any, tolerance_px: float = 0.5) -> list[PageProblem]:
    """Images outside their page's content area, and blank pages, of a laid-out document.

    Parameters
    ----------
    document : weasyprint.document.Document
        From :func:`reports.render.pdf.layout_pdf` (or ``weasyprint.HTML(...).render()``).
    tolerance_px : float
        An image may pass an edge of the content area by this much (CSS px).

    Returns
    -------
    list of PageProblem
        Empty when every image lies inside the content area of its page (between the page
        margins, so clear of the footer) and every page shows something besides headings.
    """
    problems = []
    for number, page in enumerate(document.pages, start=1):
        box = page._page_box
        left, top = box.content_box_x(), box.content_box_y()
        right, bottom = left + box.width, top + box.height
        content = False
        for child, chain in _walk(box):
            if _is_image(child):
                content = True
                x0, y0 = child.border_box_x(), child.border_box_y()
                x1, y1 = x0 + child.border_width(), y0 + child.border_height()
                excess = {
                    "left": left - x0,
                    "top": top - y0,
                    "right": x1 - right,
                    "bottom": y1 - bottom,
                }
                for side, amount in excess.items():
                    if amount > tolerance_px:
                        problems.append(
                            PageProblem(
                                number,
                                f"{_image_name(child)} leaves the content area by "
                                f"{amount:.0f} px at the {side}",
                            )
                        )
            elif _is_text(child) and not _HEADINGS & set(chain):
                content = True
        if not content:
            problems.append(PageProblem(number, "blank (nothing but headings)"))
    return problems
