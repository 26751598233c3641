"""The equal-information table: what each controller of a study is given.

Each controller declares what it knows besides the measured state
(:meth:`afsmc.controller.Controller.information`); the runner records the declaration in the
manifest (``controllers[].information``), and this module prints one row per controller,
so that a reader sees at once which contender had the state-dependent nominal model, which
bounds were measured on the true plant family, and which knew the disturbance.
"""

from __future__ import annotations

from collections.abc import Sequence

from afsmc.information import INFORMATION_FIELDS
from reports.data.manifest import ControllerRecord
from reports.render.tables import Table

__all__ = ["information_table"]


def information_table(
    controllers: Sequence[ControllerRecord], key: str = "table-information", title: str = ""
) -> Table:
    """One row per controller: its declared nominal model, bounds, disturbance, reference.

    Parameters
    ----------
    controllers : sequence of ControllerRecord
        The controllers as the manifest records them; repeated declarations (the gains of
        one family that are given the same information) are shown once, under the first
        label.
    key, title : str
        Anchor id and caption.

    Returns
    -------
    Table
        A controller that declares nothing gets "not declared" in every column.
    """
    rows = []
    seen: dict[tuple[str, ...], str] = {}
    for c in controllers:
        info = c.information
        cells = (
            tuple(str(info.get(name, "–")) for name in INFORMATION_FIELDS)
            if info
            else ("not declared",) * len(INFORMATION_FIELDS)
        )
        family = c.family or c.label
        if (family, *cells) in seen:
            continue
        seen[(family, *cells)] = c.label
        rows.append([family if family != c.label and c.swept else c.label, *cells])
    return Table(
        key,
        title or "Equal information: what each controller is given besides the measured state",
        ["controller", *INFORMATION_FIELDS.values()],
        rows,
        note=(
            "Every controller measures q and q̇ (lqr-carriage also the pendulum's carriage) and "
            "reads the reference at each sample. 'Measured over the true plant family' means a "
            "bound computed from the plants the study simulates (their mismatch range over an "
            "operating box, e.g. the pendulum's mass ×0.5 … ×2), information a designer of the "
            "AFSMC's eq. 26 does not use."
        ),
    )
