"""What a controller is given: the declaration behind the study's equal-information table.

A fair comparison states, for every contender, what it knows besides the measured state: the
nominal model (its drift f(x) and input gain G(x), state dependent, constant or learned), the
bounds its gains are derived from and where those bounds come from (design values, or
measured over the true plant family), what it knows of the disturbance, and which derivatives
of the reference it reads. :meth:`afsmc.controller.Controller.information` returns one
:class:`ControllerInformation` (None for a controller that declares nothing, e.g. a plugin
written before this existed); the runner records it in the manifest and the report prints
one row per controller (:mod:`reports.sections.information`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

__all__ = ["INFORMATION_FIELDS", "ControllerInformation"]

INFORMATION_FIELDS = {
    "drift": "nominal f(x)",
    "gain": "nominal G(x)",
    "bounds": "bounds its gains use",
    "disturbance": "disturbance bound",
    "reference": "reference read",
}
"""Field → column heading of the equal-information table, in order."""


@dataclass(frozen=True)
class ControllerInformation:
    """What a controller is given besides the measured state, one plain sentence a field.

    Parameters
    ----------
    drift : str
        What it knows of f(x) (e.g. "the nominal f(x), state dependent", "none: f̂ = 0
        learned online", "the linearisation at x = 0").
    gain : str
        What it knows of G(x).
    bounds : str
        The bounds its gains are derived from, and where they come from ("design values",
        "measured over the true plant family", "none").
    disturbance : str
        What it knows of the disturbance d ("none", or the bound and its source).
    reference : str
        Which of y_d, ẏ_d, ÿ_d (or the reference's shape) it reads.
    """

    drift: str
    gain: str
    bounds: str
    disturbance: str
    reference: str

    def __post_init__(self) -> None:
        for name in INFORMATION_FIELDS:
            value = getattr(self, name)
            if not isinstance(value, str) or not value.strip():
                raise ValueError(
                    f"ControllerInformation.{name}: got {value!r}, expected a non-empty string"
                )

    def as_dict(self) -> dict[str, str]:
        """The fields by name, in :data:`INFORMATION_FIELDS` order."""
        return asdict(self)
