"""One colour, line style and display label per controller, used by every figure.

Every figure of the report takes its colours from :func:`controller_style`, and every table
and figure lists controllers in :func:`controller_order`, so that a controller looks the same
and sits in the same place everywhere.
"""

from __future__ import annotations

from collections.abc import Iterable

__all__ = ["REFERENCE_STYLE", "controller_order", "controller_style"]

_PALETTE = {
    "afsmc": ("#1b6ac9", "-"),
    "afsmc-noadapt": ("#7fb0ec", "--"),
    "afsmc Ĝ(0)=G(q(0))": ("#17becf", "-."),  # the roa study's starting-point interventions
    "afsmc θ(0),w(0)=nominal fit": ("#bcbd22", ":"),
    "smc": ("#d62728", "-"),
    "smc-boundary": ("#ff9896", "--"),
    "lqr": ("#2ca02c", "-"),
    "fsmc": ("#9467bd", "-"),
    "smc-matched (matched K)": ("#8c564b", "-"),
    "smc-matched-boundary (matched K)": ("#c49c94", "--"),
    "sta-smc (Levant gains)": ("#ff7f0e", "-"),
    "sta-smc": ("#ff7f0e", "-"),
}
_FALLBACK = ("#393b79", "#e377c2", "#7f7f7f", "#637939", "#7b4173", "#e7ba52")
"""Colours of the labels the palette does not know: none is a palette colour, so such a label
never looks like a palette entry."""

REFERENCE_STYLE = {"color": "black", "linestyle": ":", "linewidth": 1.2, "label": "reference"}


def controller_style(label: str) -> dict[str, object]:
    """Matplotlib keyword arguments for the controller ``label`` (stable across figures).

    Parameters
    ----------
    label : str
        The controller's label in the study.

    Returns
    -------
    dict
        ``color``, ``linestyle``, ``linewidth`` (1.3) and ``label`` (``label`` itself): the
        palette's colour and line style for a known label; for another, a fallback colour
        picked from the label's characters (never a palette colour) and a dash-dot line.
    """
    if label in _PALETTE:
        color, linestyle = _PALETTE[label]
    else:
        color = _FALLBACK[sum(map(ord, label)) % len(_FALLBACK)]
        linestyle = "-."
    return {"color": color, "linestyle": linestyle, "linewidth": 1.3, "label": label}


def controller_order(labels: Iterable[str]) -> list[str]:
    """Distinct ``labels`` in the report's order: the known controllers first, then sorted.

    Parameters
    ----------
    labels : iterable of str
        Controller labels, possibly repeated.

    Returns
    -------
    list of str
        Each label once: those of the palette in palette order, the others alphabetically.
    """
    distinct = {str(label) for label in labels}
    known = [label for label in _PALETTE if label in distinct]
    return known + sorted(distinct - set(known))
