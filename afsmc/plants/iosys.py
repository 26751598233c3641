"""Any registered plant as a python-control system, and its linearisation.

:func:`plant_system` wraps a :class:`~afsmc.plants.contract.Plant`'s compiled derivative as a
continuous-time :class:`control.NonlinearIOSystem` with inputs (u1, u2), states and outputs
the plant's states; :func:`linearise_plant` linearises it by :func:`control.linearize`. The
pendulum's own, richer system (disturbance inputs, the carriage optional) is
:func:`afsmc.plant_iosys.plant_nlsys`.
"""

from __future__ import annotations

from typing import Any

import control
import numpy as np

from afsmc.plants.contract import Plant

__all__ = ["linearise_plant", "plant_system"]


def plant_system(plant: Plant, p: np.ndarray | None = None, *, name: str = "plant") -> Any:
    """``plant`` as a :class:`control.NonlinearIOSystem` ẋ = f(x, u), y = x.

    Parameters
    ----------
    plant : Plant
        The plant declaration.
    p : ndarray, optional
        Packed parameters (default the plant's nominal, :meth:`Plant.packed`).
    name : str
        The system's name.

    Returns
    -------
    control.NonlinearIOSystem
    """
    packed = plant.packed() if p is None else np.ascontiguousarray(p, dtype=np.float64)
    no_torque = np.zeros(2)

    def update(t: float, x: np.ndarray, u: np.ndarray, params: Any) -> np.ndarray:
        dx = np.empty(plant.n_states)
        plant.derivative(
            np.ascontiguousarray(x, dtype=np.float64),
            np.ascontiguousarray(u, dtype=np.float64),
            no_torque,
            packed,
            dx,
        )
        return dx

    return control.nlsys(
        update,
        None,
        inputs=list(plant.inputs),
        states=list(plant.state_names),
        outputs=list(plant.state_names),
        name=name,
    )


def linearise_plant(
    plant: Plant, p: np.ndarray | None = None, x_eq: Any = None
) -> tuple[np.ndarray, np.ndarray]:
    """A and B of (q1, q2, q̇1, q̇2) linearised about ``x_eq`` (default 0), u = 0.

    Parameters
    ----------
    plant : Plant
        The plant declaration.
    p : ndarray, optional
        Packed parameters (default the nominal ones).
    x_eq : array_like, optional
        The operating point (default the origin; it must be an equilibrium at u = 0).

    Returns
    -------
    A : ndarray, shape (4, 4)
    B : ndarray, shape (4, 2)
        Of the first four states (further states, e.g. a carriage, are dropped).
    """
    system = plant_system(plant, p)
    x = np.zeros(plant.n_states) if x_eq is None else np.asarray(x_eq, dtype=np.float64)
    linear = control.linearize(system, x, np.zeros(2))
    return np.asarray(linear.A)[:4, :4], np.asarray(linear.B)[:4, :]
