"""The python-control version of the sampled loop that ``afsmc-study bench`` times against."""

from __future__ import annotations

import numpy as np
import pytest

from afsmc.registry import make_controller
from study.bench_python_control import sampled_closed_loop_response
from study.simulator import SimulationSettings, simulate


@pytest.mark.parametrize("name", ["lqr", "afsmc"])
def test_sampled_python_control_loop_computes_the_simulators_numbers(name):
    controller = make_controller(name)
    response = sampled_closed_loop_response(controller, (0.2, 0.2, 0.0, 0.0), T=0.05)
    reference = simulate(controller, settings=SimulationSettings(T=0.05))
    assert response.outputs.shape == (6, 51)
    # same kernel, same RK4 step, same t_k = k Ts: the same loop, so the same numbers
    np.testing.assert_array_equal(response.outputs[0:4].T, reference.states)
    np.testing.assert_array_equal(response.outputs[4:6].T, reference.inputs)
    assert not np.allclose(reference.states[-1], reference.states[0])  # the loop moved


def test_sampled_loop_refuses_bad_arguments():
    controller = make_controller("lqr")
    with pytest.raises(ValueError, match="T, Ts"):
        sampled_closed_loop_response(controller, T=0.0)
    with pytest.raises(ValueError, match="x0"):
        sampled_closed_loop_response(controller, (0.2, 0.2))
