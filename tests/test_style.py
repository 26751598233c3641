"""reports.style: a label the palette does not know never looks like one it knows."""

from __future__ import annotations

import pytest

from reports.style import _FALLBACK, _PALETTE, REFERENCE_STYLE, controller_order, controller_style

UNKNOWN = [
    "afsmc-cl",
    "lqr-carriage",
    "slotine-li",
    "smc [tuned]",
    "afsmc Ĝ(0)=G(q(0)) f_max=16",
    *(f"plugin-{i}" for i in range(64)),
]
"""Labels outside the palette: bundled ones, a tuned one and enough to reach every slot."""


@pytest.mark.parametrize("label", UNKNOWN)
def test_an_unknown_label_takes_no_palette_colour(label: str) -> None:
    assert label not in _PALETTE
    style = controller_style(label)
    palette_colours = {colour for colour, _ in _PALETTE.values()} | {REFERENCE_STYLE["color"]}
    assert style["color"] not in palette_colours
    assert style["label"] == label


def test_every_fallback_colour_is_reached_and_the_styles_are_stable() -> None:
    colours = {controller_style(label)["color"] for label in UNKNOWN}
    assert len(colours) == len(_FALLBACK)
    assert controller_style("afsmc-cl") == controller_style("afsmc-cl")
    assert controller_style("afsmc") == {
        "color": "#1b6ac9",
        "linestyle": "-",
        "linewidth": 1.3,
        "label": "afsmc",
    }
    assert controller_order(["zeta", "lqr", "afsmc", "lqr"]) == ["afsmc", "lqr", "zeta"]
