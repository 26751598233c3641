"""Does every searched parameter matter? The training objectives at the two ends of its range.

A dimension the objectives do not feel only dilutes the budget of its controller (its trial
count is ``trials_per_dimension`` × its dimensions) and makes its Pareto front look searched
when it is not: the AFSMC's ``adaptation_scale`` moves the tail RMS by ~1e-5 % over three
decades. :func:`dimension_effects` evaluates a controller on the training scenarios with one
dimension at its ``low`` and then at its ``high`` end, every other dimension at the centre of
its range (geometric on a log scale), and reports the relative change of each objective;
:func:`inert_dimensions` lists those whose larger change is below a tolerance
(:data:`INERT_TOLERANCE` by default). ``afsmc-study tune CONFIG --check-dimensions`` prints
them; ``tests/test_tune.py`` holds the bundled configs to none.
"""

from __future__ import annotations

from dataclasses import dataclass

from study.tune.config import TuneConfig, TunedController
from study.tune.search import evaluate

__all__ = ["INERT_TOLERANCE", "DimensionEffect", "dimension_effects", "inert_dimensions"]

INERT_TOLERANCE = 0.01
"""A dimension changing neither training objective by 1 % over its range is inert."""


@dataclass(frozen=True)
class DimensionEffect:
    """The training objectives of one controller at both ends of one searched parameter.

    Attributes
    ----------
    controller : str
        The controller's label.
    dimension : str
        The parameter.
    low : float
        The lower end of the range.
    high : float
        The upper end of the range.
    rms_low : float
        Mean training tail RMS at the lower end, rad.
    rms_high : float
        Mean training tail RMS at the upper end, rad.
    tv_low : float
        Mean training TV(u) at the lower end, N.
    tv_high : float
        Mean training TV(u) at the upper end, N.
    """

    controller: str
    dimension: str
    low: float
    high: float
    rms_low: float
    rms_high: float
    tv_low: float
    tv_high: float

    @property
    def change(self) -> float:
        """The larger relative change of the two objectives, |a − b| / max(|a|, |b|)."""
        return max(_relative(self.rms_low, self.rms_high), _relative(self.tv_low, self.tv_high))


def _relative(a: float, b: float) -> float:
    scale = max(abs(a), abs(b))
    return abs(a - b) / scale if scale > 0 else 0.0


def dimension_effects(config: TuneConfig, controller: TunedController) -> list[DimensionEffect]:
    """The effect of each of ``controller``'s dimensions on the training objectives.

    Parameters
    ----------
    config : TuneConfig
        The tune config (its ``[train]`` scenarios).
    controller : TunedController
        One of its controllers.

    Returns
    -------
    list of DimensionEffect
        One per dimension, in the order of its ``space``.
    """
    centre = {dim.name: dim.centre for dim in controller.space}
    out = []
    for dim in controller.space:
        ends = [
            evaluate(config, config.train, controller, {**centre, dim.name: value})
            for value in (dim.low, dim.high)
        ]
        out.append(
            DimensionEffect(
                controller.entry.label,
                dim.name,
                dim.low,
                dim.high,
                ends[0]["rms"],
                ends[1]["rms"],
                ends[0]["tv"],
                ends[1]["tv"],
            )
        )
    return out


def inert_dimensions(
    config: TuneConfig, tolerance: float = INERT_TOLERANCE
) -> list[DimensionEffect]:
    """The dimensions of every controller of ``config`` whose change is below ``tolerance``.

    Parameters
    ----------
    config : TuneConfig
        The tune config.
    tolerance : float
        The smallest relative change (of either training objective) that counts.

    Returns
    -------
    list of DimensionEffect
        The inert ones (empty when every dimension matters).

    Raises
    ------
    ValueError
        If ``tolerance`` is not in (0, 1).
    """
    if not 0 < tolerance < 1:
        raise ValueError(f"tolerance: got {tolerance!r}, expected a number in (0, 1)")
    return [
        effect
        for controller in config.controllers
        for effect in dimension_effects(config, controller)
        if effect.change < tolerance
    ]
