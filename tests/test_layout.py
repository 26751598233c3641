"""Packed parameter vectors: one declared layout each, packing by name, the codes as enums."""

from __future__ import annotations

import numpy as np
import pytest

import afsmc.adaptive_kernel as kernel
from afsmc.adaptive import make_afsmc
from afsmc.adaptive_layout import AFSMC_LAYOUT
from afsmc.controller import STATUS_CODES, Status
from afsmc.layout import ParameterLayout
from afsmc.plant_models import PLANT_MODELS, PlantModel
from afsmc.registry import make_controller
from afsmc.signals.disturbances import DISTURBANCE_KINDS, LAYOUT, Disturbance, DisturbanceKind
from afsmc.sliding import BLEND_SURFACE, Blend
from study.sim.result import FAILURE_CAUSES, FailureCause


def test_offsets_follow_the_declared_order() -> None:
    layout = ParameterLayout("x", [("a", 2), ("b", 1), ("c", 4)])
    assert [layout.offset(n) for n in "abc"] == [0, 2, 3]
    assert layout.size == 7
    assert type(layout.offset("c")) is int  # numba freezes a plain int global
    with pytest.raises(KeyError, match="no field 'd', expected one of a, b, c"):
        layout.offset("d")
    with pytest.raises(ValueError, match="'a' declared twice"):
        ParameterLayout("x", [("a", 1), ("a", 2)])


def test_pack_checks_names_and_lengths_and_unpack_inverts_it() -> None:
    layout = ParameterLayout("x", [("a", 2), ("b", 1), ("g", 4)])
    values = {"a": (1.0, 2.0), "b": 3, "g": [[4.0, 5.0], [6.0, 7.0]]}
    p = layout.pack(values)
    np.testing.assert_array_equal(p, [1, 2, 3, 4, 5, 6, 7])
    assert layout.unpack(p) == {"a": [1.0, 2.0], "b": 3.0, "g": [4.0, 5.0, 6.0, 7.0]}
    with pytest.raises(ValueError, match=r"x\.a: got \(1\.0,\), expected 2 numbers"):
        layout.pack({**values, "a": (1.0,)})
    with pytest.raises(ValueError, match=r"x\.b: got 'fast', expected 1 number"):
        layout.pack({**values, "b": "fast"})
    with pytest.raises(ValueError, match=r"missing: g"):
        layout.pack({"a": (1, 2), "b": 1})
    with pytest.raises(ValueError, match=r"unknown: h"):
        layout.pack({**values, "h": 1})


def test_the_afsmc_header_keeps_the_offsets_stored_results_were_made_with() -> None:
    # the kernel's constants before the layout was declared: results must stay bit-identical
    old = {"_ALPHA1": 0, "_ALPHA2": 2, "_K": 4, "_ETA": 6, "_FMAX": 8, "_GMAX": 10}
    old |= {"_GAMMA": 14, "_BETA": 16, "_PHI": 20, "_MTHETA": 21, "_MW": 22, "_DETMIN": 23}
    old |= {"_HITTING": 24, "_BLEND": 25, "_NSETS": 26}
    assert {name: getattr(kernel, name) for name in old} == old
    # appended since: whether θ0 and w0 are row-constant, and the six row values
    assert (kernel._ROWS_CONSTANT, kernel._ROW_VALUES, kernel.HEADER) == (27, 28, 34)
    afsmc = make_afsmc(blend="surface", adaptation_scale=0.5, K=3.0)
    head = AFSMC_LAYOUT.unpack(afsmc.parameters())
    assert head["K"] == [3.0, 3.0]
    assert head["gamma"] == [0.05, 0.05]
    assert head["blend"] == BLEND_SURFACE == Blend.SURFACE
    assert head["n_sets"] == len(afsmc.grid.centres)


@pytest.mark.parametrize("name", ["lqr", "lqr-carriage", "smc", "sta-smc"])
def test_each_baseline_vector_is_exactly_its_layout(name: str) -> None:
    controller = make_controller(name)
    module = __import__(type(controller).__module__, fromlist=["LAYOUT"])
    p = controller.parameters()
    assert p.shape == (module.LAYOUT.size,)
    flat = np.concatenate([np.ravel(v) for v in module.LAYOUT.unpack(p).values()])
    np.testing.assert_array_equal(flat, p)


def test_smc_records_its_nominal_model_as_a_plant_model_code() -> None:
    from baselines.model_smc import LAYOUT as SMC_LAYOUT

    p = make_controller("smc", nominal_model="rigid").parameters()
    assert PlantModel(int(SMC_LAYOUT.unpack(p)["nominal_model"])) is PlantModel.RIGID


def test_disturbance_vector_and_kind_codes() -> None:
    step = Disturbance.from_mapping({"kind": "step", "amplitude": 0.2, "t_on": 1.5})
    head = LAYOUT.unpack(step.as_array())
    assert head["amplitude"] == [0.2, 0.2]
    assert head["t_on"] == 1.5
    assert DisturbanceKind(step.code) is DisturbanceKind.STEP
    np.testing.assert_array_equal(step(1.4), [0.0, 0.0])
    np.testing.assert_array_equal(step(1.5), [0.2, 0.2])
    assert DISTURBANCE_KINDS == ("none", "constant", "step", "sinusoid", "impulse", "noise")


def test_codes_are_enums_with_the_stored_values() -> None:
    assert STATUS_CODES == (0, 1)
    assert Status(1) is Status.SINGULAR_GAIN
    assert PLANT_MODELS == {"paper": 0, "rigid": 1, "arm": 2}
    assert (int(Blend.INPUT), int(Blend.SURFACE)) == (0, 1)
    assert FAILURE_CAUSES[int(FailureCause.FELL)] == "pendulum angle beyond pi/2 (fell)"
    assert FAILURE_CAUSES[0] == ""
    assert FailureCause.SINGULAR_GAIN.text == "controller gain estimate singular"


def test_packed_header_names_what_the_kernel_reads() -> None:
    lqr = make_controller("lqr")
    header = lqr.packed_header()
    assert header is not None
    np.testing.assert_array_equal(header["K"], np.ravel(lqr.K))
    assert make_controller("fsmc").packed_header() == AFSMC_LAYOUT.unpack(
        make_controller("fsmc").parameters()
    )


def test_plant_and_reference_vectors_keep_their_slots() -> None:
    """The plant kernels and the reference read fixed slots; the layouts pin them."""
    from afsmc.plant import NOMINAL, PLANT_LAYOUT, PendulumParameters
    from afsmc.signals.reference import PAPER_REFERENCE, REFERENCE_LAYOUT, SinusoidalReference

    assert [(f.name, f.offset) for f in PLANT_LAYOUT.fields] == [
        ("m0", 0),
        ("m1", 1),
        ("l", 2),
        ("g", 3),
    ]
    np.testing.assert_array_equal(
        PendulumParameters(1.5, 0.25, 0.75, 9.0).as_array(), [1.5, 0.25, 0.75, 9.0]
    )
    assert PLANT_LAYOUT.unpack(NOMINAL.as_array()) == {"m0": 1.0, "m1": 0.5, "l": 0.5, "g": 9.81}
    ref = SinusoidalReference((0.1, 0.2), (1.0, 2.0), (0.3, 0.4), (0.5, 0.6))
    np.testing.assert_array_equal(ref.as_array(), [0.1, 0.2, 1.0, 2.0, 0.3, 0.4, 0.5, 0.6])
    assert REFERENCE_LAYOUT.size == 8
    # the compiled reference reads them where the layout says: y_d2(0) = A2 sin(φ2) + c2
    assert ref(0.0)[1] == 0.2 * np.sin(0.4) + 0.6
    assert PAPER_REFERENCE(0.0)[1] == np.pi / 10
