"""The super-twisting report blocks: visited box and certificate, and the Ts scalings."""

from __future__ import annotations

import pytest

from afsmc.registry import make_controller
from baselines.super_twisting import DESIGN_BOX, MO_BOX
from reports.render.figures import EmbeddedFigure
from reports.render.html import Paragraph
from reports.render.tables import Table
from reports.sections.sta_sweep import loglog_slope, ts_sweep
from reports.sections.sta_visited import Box, box_scenarios, check_box, visited_boxes


def _worst_start() -> list:
    """The subset's scenario with the largest transient: m1 × 0.5 from q(0) = (0.6, −0.6)."""
    return [
        s
        for s in box_scenarios()
        if s.scenario.mass.m1 == 0.5
        and tuple(s.scenario.q0) == (0.6, -0.6)
        and s.scenario.disturbance.label == "none"
    ]


@pytest.mark.slow  # four rate bounds L over boxes: ~3 s
def test_levant_gains_are_certified_in_the_tail_but_not_over_the_transient() -> None:
    specs = _worst_start()
    assert len(specs) == 1
    boxes = visited_boxes("levant", specs)
    run, tail = boxes["run"], boxes["tail"]
    design = Box(*DESIGN_BOX)
    assert run.qdot > design.qdot  # leaves the design box
    assert run.qddot > 5 * design.qddot
    assert tail.q < design.q
    assert tail.qddot < design.qddot
    params = make_controller("sta-smc").params
    k1, k2 = params.k1[0], params.k2[0]
    assert check_box(k1, k2, design).levant_holds
    over_run = check_box(k1, k2, run.rounded_up())
    assert not over_run.levant_holds
    assert not over_run.mo_holds
    over_tail = check_box(k1, k2, tail.rounded_up())
    assert over_tail.levant_holds
    assert over_tail.mo_holds


def test_moreno_osorio_gains_stay_in_their_box_and_are_certified_over_it() -> None:
    run = visited_boxes("moreno-osorio", _worst_start())["run"]
    assert run.q <= MO_BOX[0]
    assert run.qdot <= MO_BOX[1]
    assert run.qddot <= MO_BOX[2]
    params = make_controller("sta-smc", gains="moreno-osorio").params
    assert check_box(params.k1[0], params.k2[0], run.rounded_up()).mo_holds


def test_rounding_up_contains_the_box() -> None:
    box = Box(0.3141, 1.6803, 45.12)
    up = box.rounded_up()
    assert (up.q, up.qdot, up.qddot) == pytest.approx((0.32, 1.7, 46.0))
    assert Box(0.32, 1.7, 46.0).rounded_up() == Box(0.32, 1.7, 46.0)


def test_sta_tail_rms_goes_as_ts_squared_and_tv_does_not_change() -> None:
    rows = ts_sweep({"sta": ("sta-smc", {}), "layer": ("smc-boundary", {})}, {"nominal": 1.0})
    sta = [r for r in rows if r["controller"] == "sta"]
    ts = [r["Ts"] for r in sta]
    assert all(r["success"] for r in rows)
    assert 1.5 < loglog_slope(ts, [r["rms_tail"] for r in sta]) < 2.5
    tv = [r["u_tv"] for r in sta]
    assert max(tv) / min(tv) < 1.5
    du = [r["du_rms"] for r in sta]
    assert max(du) / min(du) < 1.5
    # the period-2 cycle: its amplitude ∝ Ts, s changes sign at (almost) every sample
    assert 0.8 < loglog_slope(ts, [r["period2"] for r in sta]) < 1.2
    assert min(r["s_flips"] for r in sta) > 0.9
    # a boundary layer has no such cycle: its Nyquist amplitude is far smaller
    layer = [r for r in rows if r["controller"] == "layer"]
    assert all(b["period2"] < 1e-2 * a["period2"] for a, b in zip(sta, layer, strict=True))
    assert max(r["s_flips"] for r in layer) < 0.01


@pytest.mark.slow
def test_blocks_are_generated() -> None:
    from reports.sections.super_twisting import super_twisting_blocks

    blocks = super_twisting_blocks()
    assert [type(b) for b in blocks] == [
        Paragraph,
        Table,
        Paragraph,
        Table,
        EmbeddedFigure,
        Paragraph,
        Paragraph,
    ]
    certificate = blocks[1]
    assert isinstance(certificate, Table)
    assert any("fails" in str(cell) for row in certificate.rows for cell in row)
    sentence = blocks[2]
    assert isinstance(sentence, Paragraph)
    assert "fails on visited, whole run" in sentence.text


def test_the_module_docstring_counts_the_runs_it_makes() -> None:
    """The docstring's run count and swept controllers are those of the code: the visited
    box once per gain rule, the Ts sweep, one paper-case run; no AFSMC in the sweep."""
    from reports.sections import super_twisting
    from reports.sections.sta_sweep import SWEEP_CONTROLLERS, SWEEP_PLANTS, SWEEP_TS

    boxes = len(super_twisting.STA_LABELS) * len(box_scenarios())  # one per gain rule
    sweep = len(SWEEP_CONTROLLERS) * len(SWEEP_PLANTS) * len(SWEEP_TS)
    doc = " ".join((super_twisting.__doc__ or "").split())
    assert f"{boxes + sweep + 1} runs of 20 s" in doc
    assert f"once per gain rule ({boxes}), the {sweep} of the Ts sweep" in doc
    assert "afsmc" not in {name for name, _ in SWEEP_CONTROLLERS.values()}
    assert "the AFSMC is left out" in doc


def test_the_cache_key_follows_the_simulator_that_makes_the_numbers(monkeypatch) -> None:
    from reports.data import computed_cache
    from reports.sections import super_twisting

    key = super_twisting._key()
    real = computed_cache._source_sha256

    def edited(name: str) -> str:  # the simulator's source edited, nothing else
        return "edited" if name == "study.sim.simulator" else real(name)

    monkeypatch.setattr(computed_cache, "_source_sha256", edited)
    assert super_twisting._key() != key  # the cached sweep is recomputed, not shown stale
