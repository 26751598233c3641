"""The python-control version of the sampled loop that ``afsmc-study bench`` times against."""

from __future__ import annotations

import numpy as np
import pytest

from afsmc.registry import make_controller
from study.bench.python_control import sampled_closed_loop_response
from study.sim.simulator import SimulationSettings, simulate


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


@pytest.mark.parametrize("name", ["lqr", "afsmc"])
def test_the_numpy_loop_computes_the_simulators_numbers_to_rounding(name):
    """The law and the RK4 step written in numpy (as a python-control user would): the same
    closed loop, so the same run up to the rounding of numpy's sums and 2×2 solves."""
    controller = make_controller(name)
    response = sampled_closed_loop_response(controller, T=0.2, numpy=True)
    reference = simulate(controller, settings=SimulationSettings(T=0.2))
    np.testing.assert_allclose(response.outputs[0:4].T, reference.states, rtol=0, atol=1e-12)
    np.testing.assert_allclose(response.outputs[4:6].T, reference.inputs, rtol=0, atol=1e-9)
    assert np.abs(reference.inputs).max() > 1.0  # a real control effort, not zeros compared


def test_the_numpy_loop_names_the_controllers_it_has_and_refuses_others():
    with pytest.raises(TypeError, match="expected the AFSMC or the LQR"):
        sampled_closed_loop_response(make_controller("smc"), T=0.01, numpy=True)


@pytest.mark.parametrize("n_sets", [5, 9])
def test_the_numpy_afsmc_is_the_kernels_law_one_sample_at_a_time(n_sets):
    """Sample by sample from the same z, x and r: u and the next z (θ, w after the adaptive
    laws with projection) agree with the compiled kernel to rounding. 9 sets per input are
    6,561 rules, more than the kernel's stack buffer holds: its heap path."""
    from afsmc.adaptive import AdaptiveFuzzySlidingMode
    from afsmc.adaptive_kernel import MAX_STACK_RULES
    from afsmc.fuzzy import GaussianGrid
    from study.bench.numpy_loop import NumpyAFSMC
    from study.bench.python_control import compiled_law

    if n_sets == 5:
        controller = make_controller("afsmc")  # the paper's 625 rules, on the stack
    else:
        grid = GaussianGrid(centres=tuple(np.linspace(-0.4, 0.4, n_sets)), width=0.5)
        controller = AdaptiveFuzzySlidingMode(grid=grid)
    assert (controller.grid.n_rules > MAX_STACK_RULES) == (n_sets == 9)
    law, kernel = NumpyAFSMC(controller, 1e-3), compiled_law(controller, 1e-3)
    run = simulate(controller, settings=SimulationSettings(T=0.3))
    z = controller.initial_state(np.zeros(8))
    for k in range(0, 300, 37):
        x = np.concatenate([run.states[k], run.carriage[k]])
        u_np, z_np = law(k * 1e-3, z, x, run.reference[k])
        u_c, z_c = kernel(k * 1e-3, z, x, run.reference[k])
        np.testing.assert_allclose(u_np, u_c, rtol=1e-11, atol=1e-12)
        np.testing.assert_allclose(z_np, z_c, rtol=1e-11, atol=1e-15)
        assert np.abs(z_c - z).max() > 0.0  # the laws moved θ, w
        z = z_c


def test_sampled_loop_refuses_bad_arguments():
    controller = make_controller("lqr")
    with pytest.raises(ValueError, match="T, Ts"):
        sampled_closed_loop_response(controller, T=0.0)
    with pytest.raises(ValueError, match="x0"):
        sampled_closed_loop_response(controller, (0.2, 0.2))
