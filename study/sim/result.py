"""The result of one closed-loop run, in the spirit of python-control's TimeResponseData."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import IntEnum
from typing import Any

import numpy as np
import pandas as pd

__all__ = ["FAILURE_CAUSES", "FailureCause", "SimulationResult"]


class FailureCause(IntEnum):
    """Why a run ended early: the code the simulator's loop returns (0: it did not).

    Calling the class looks a member up by its code; the other parameters are
    :class:`enum.Enum`'s functional API, inherited, which an enumeration with members
    refuses.

    Parameters
    ----------
    value : int or FailureCause
        The code (0 … 5) whose member is returned; a code of no member raises ``ValueError``.
    names : None
        Member names of a new enumeration: anything but None raises ``TypeError`` (this one
        cannot be extended).
    module : None
        The functional API's module of a new enumeration (unused).
    qualname : None
        The functional API's qualified name of a new enumeration (unused).
    type : None
        The functional API's mix-in type of a new enumeration (unused).
    start : int
        The functional API's first value of a new enumeration (unused).
    boundary : None
        The functional API's flag boundary of a new enumeration (unused).
    """

    NONE = 0
    NONFINITE_STATE = 1
    FELL = 2
    SINGULAR_GAIN = 3
    NONFINITE_CONTROL = 4
    OFF_TRACK = 5

    @property
    def text(self) -> str:
        """The words stored in the results' ``cause`` column (empty for :attr:`NONE`)."""
        return _CAUSE_TEXT[self]


_CAUSE_TEXT = {
    FailureCause.NONE: "",
    FailureCause.NONFINITE_STATE: "non-finite plant state",
    FailureCause.FELL: "pendulum angle beyond pi/2 (fell)",
    FailureCause.SINGULAR_GAIN: "controller gain estimate singular",
    FailureCause.NONFINITE_CONTROL: "non-finite control",
    FailureCause.OFF_TRACK: "carriage beyond the track limit",
}

FAILURE_CAUSES = {int(cause): cause.text for cause in FailureCause}
"""Code → the stored ``cause`` text, for every :class:`FailureCause`."""


@dataclass
class SimulationResult:
    """Time series and outcome of one run.

    Attributes
    ----------
    time : ndarray, shape (n,)
        Sample times t_k = k Ts, s.
    states : ndarray, shape (n, 4)
        Plant state (q1, q2, q̇1, q̇2) at t_k (rad, rad/s).
    inputs : ndarray, shape (n, 2)
        Control u_k held over [t_k, t_k+1) (N); at the last sample, the value it would hold.
    reference : ndarray, shape (n, 6)
        (y_d, ẏ_d, ÿ_d) at t_k.
    disturbance : ndarray, shape (n, 2)
        Torque disturbance d(t_k) (N·m).
    sliding : ndarray, shape (n, 2)
        Sliding variables s_i reported by the controller (NaN where it has none).
    adaptation : ndarray, shape (n, 2)
        ‖θ − θ0‖ and ‖w − w0‖ after each sample (0 for non-adaptive controllers).
    success : bool
        False when the run diverged or the controller failed before the end.
    message : str
        Empty on success, else the cause and time of the failure.
    t_fail : float
        Time of the failure, s (NaN on success).
    cause : str
        Short failure cause (empty on success).
    wall_time : float
        Wall-clock seconds of the simulation kernel.
    meta : dict
        Controller, plant and scenario description.
    carriage : ndarray, shape (n, 4)
        The track states of a plant on a track (the pendulum's carriage: xc, yc, ẋc, ẏc, m and
        m/s) at t_k; NaN when the plant has none or the run did not record them.
    further_states : ndarray, shape (n, k), optional
        The plant's states after (q1, q2, q̇1, q̇2), named by ``further_names``; default the
        carriage's four (the pendulum's layout).
    further_names : tuple of str
        Their names (the plant's state layout, :mod:`afsmc.plants.contract`).
    applied : ndarray, shape (n, 2), optional
        The force the plant felt at t_k, the output of a real actuator
        (:mod:`afsmc.hardware.actuator`); None for the ideal actuator, where it is ``inputs``.
    """

    time: np.ndarray
    states: np.ndarray
    inputs: np.ndarray
    reference: np.ndarray
    disturbance: np.ndarray
    sliding: np.ndarray
    adaptation: np.ndarray
    success: bool
    message: str = ""
    t_fail: float = float("nan")
    cause: str = ""
    wall_time: float = 0.0
    meta: dict[str, Any] = field(default_factory=dict)
    carriage: np.ndarray | None = None
    further_states: np.ndarray | None = None
    further_names: tuple[str, ...] = ("xc", "yc", "xc_dot", "yc_dot")
    applied: np.ndarray | None = None

    @property
    def applied_force(self) -> np.ndarray:
        """The force the plant felt at each sample: the actuator's output, else ``inputs``."""
        return self.inputs if self.applied is None else self.applied

    def __post_init__(self) -> None:
        if self.further_states is None:
            if self.carriage is not None and len(self.further_names) == 4:
                self.further_states = self.carriage
            else:
                self.further_states = np.full((len(self.time), len(self.further_names)), np.nan)
        if self.carriage is None:
            self.carriage = np.full((len(self.time), 4), np.nan)

    @property
    def errors(self) -> np.ndarray:
        """Tracking errors e = y_d − y (eq. 2), shape (n, 2)."""
        return self.reference[:, 0:2] - self.states[:, 0:2]

    @property
    def error_rates(self) -> np.ndarray:
        """ė = ẏ_d − ẏ, shape (n, 2)."""
        return self.reference[:, 2:4] - self.states[:, 2:4]

    def column_blocks(
        self, rows: np.ndarray | slice | None = None
    ) -> list[tuple[tuple[str, ...], np.ndarray]]:
        """The columns of :meth:`to_pandas` in blocks: each a 2-D array and its columns' names.

        Parameters
        ----------
        rows : ndarray of int or slice, optional
            Sample indices to take (default: every sample); a slice takes views.

        Returns
        -------
        list of tuple
            (names, array of shape (m, len(names))) in table order: ``time`` (as an (m, 1)
            view), the states, the reference's first four columns, the errors (computed here),
            the inputs, d, s, the norms, the plant's further states (such as the carriage) and,
            with a real actuator, the force the plant felt (``u1_applied``, ``u2_applied``).
        """
        take = slice(None) if rows is None else rows
        states, reference = self.states[take], self.reference[take]
        further = self.further_states
        assert further is not None
        blocks = [
            (("time",), self.time[take, None]),
            (("q1", "q2", "q1_dot", "q2_dot"), states[:, 0:4]),
            (("qd1", "qd2", "qd1_dot", "qd2_dot"), reference[:, 0:4]),
            (("e1", "e2"), reference[:, 0:2] - states[:, 0:2]),
            (("u1", "u2"), self.inputs[take]),
            (("d1", "d2"), self.disturbance[take]),
            (("s1", "s2"), self.sliding[take]),
            (("theta_drift", "w_drift"), self.adaptation[take]),
            (tuple(self.further_names), further[take]),
        ]
        if self.applied is not None:  # a real actuator: the force the plant felt
            blocks.append((("u1_applied", "u2_applied"), self.applied[take]))
        return blocks

    def columns(self, rows: np.ndarray | slice | None = None) -> dict[str, np.ndarray]:
        """The columns of :meth:`to_pandas` as arrays, of every sample or of ``rows`` only.

        Parameters
        ----------
        rows : ndarray of int or slice, optional
            Sample indices to take (default: every sample); a slice takes views.

        Returns
        -------
        dict
            Column name → array (time, states, reference, errors, inputs, d, s, norms, the
            plant's further states such as the carriage), in table order
            (:meth:`column_blocks`, column by column).
        """
        return {
            name: block[:, i]
            for names, block in self.column_blocks(rows)
            for i, name in enumerate(names)
        }

    def to_pandas(self) -> pd.DataFrame:
        """One row per sample: time, states, reference, errors, inputs, d, s, norms, carriage."""
        return pd.DataFrame(self.columns())
