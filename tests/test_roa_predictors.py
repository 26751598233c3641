"""The roa section's predictor comparison and interventions, on tables built to know the answer."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from reports.data.params import first_params
from reports.data.result_set import ResultSet
from reports.sections import gain_predictors as gp
from reports.sections import roa_interventions as ri
from reports.sections.gain_alignment import lambda_min, success_auc

ANGLES = (-0.6, -0.3, 0.0, 0.3, 0.6)


def _runs(label: str, params: dict, fails: set[tuple[float, float]], name: str = "afsmc"):
    rows = []
    for a in ANGLES:
        for b in ANGLES:
            failed = (a, b) in fails
            rows.append(
                {
                    "run_id": f"{label}-{a}-{b}",
                    "controller": label,
                    "controller_name": name,
                    "params": json.dumps(params),
                    "q1_0": a,
                    "q2_0": b,
                    "success": not failed,
                    "t_fail": 0.3 + abs(a) if failed else math.nan,
                }
            )
    return rows


FAIL_BASE = {(a, b) for a in ANGLES for b in ANGLES if max(abs(a), abs(b)) >= 0.6}
FAIL_MEASURED = {(-0.6, -0.6), (0.6, 0.6), (0.0, 0.3)}  # 14 rescued, 1 new failure


def _table() -> pd.DataFrame:
    return pd.DataFrame(
        _runs("afsmc", {}, FAIL_BASE)
        + _runs("afsmc Ĝ(0)=G(q(0))", {"initial_gain": "measured"}, FAIL_MEASURED)
        + _runs("afsmc-noadapt", {"adaptation_scale": 0}, FAIL_BASE)
        + _runs("afsmc slow", {"initial_gain": "measured", "gamma": 0.2}, set())
        + _runs("smc", {}, set(), name="smc")
    )


class _Series(ResultSet):
    """A ResultSet whose time series are made up: q(t) moves linearly from q(0) to 0 (success)
    or to twice q(0) (failure), sampled every 0.1 s up to 1.5 s or t_fail."""

    def timeseries(self, run_id: str) -> pd.DataFrame | None:
        run = self.metrics.set_index("run_id").loc[run_id]
        end = 1.5 if run["success"] else float(run["t_fail"])
        t = np.arange(0.0, end + 1e-9, 0.1)
        target = 0.0 if run["success"] else 2.0
        share = t / end
        q1 = run["q1_0"] * (1 - share + target * share)
        q2 = run["q2_0"] * (1 - share + target * share)
        return pd.DataFrame({"time": t, "q1": q1, "q2": q2, "w_drift": 1e-4 * share})


def test_sym_lambda_min_is_the_smallest_eigenvalue_of_the_symmetric_part() -> None:
    M = np.random.default_rng(3).normal(size=(50, 2, 2))
    expected = np.linalg.eigvalsh(0.5 * (M + np.swapaxes(M, 1, 2)))[:, 0]
    np.testing.assert_allclose(gp.sym_lambda_min(M), expected, rtol=1e-12, atol=1e-14)


def test_auc_and_best_threshold() -> None:
    ok = pd.Series([True, True, False, False, True])
    assert success_auc(pd.Series([5.0, 4.0, 1.0, 2.0, 3.0]), ok) == 1.0
    assert success_auc(pd.Series([1.0, 2.0, 5.0, 4.0, 0.0]), ok) == 0.0
    assert success_auc(pd.Series([1.0] * 5), ok) == 0.5
    assert gp.best_threshold_errors(pd.Series([5.0, 4.0, 1.0, 2.0, 3.0]), ok) == 0
    assert gp.best_threshold_errors(pd.Series([5.0, 4.0, 3.5, 2.0, 3.0]), ok) == 1


def test_interventions_are_the_afsmcs_differing_only_in_the_start() -> None:
    assert ri.intervention_labels(_table()) == ["afsmc Ĝ(0)=G(q(0))"]
    assert ri.intervention_labels(_table(), baseline="nothing") == []


def test_a_missing_params_cell_is_no_overrides_and_a_bad_one_a_clear_error() -> None:
    """A NaN cell (a table concatenated with one without the column) reads as no overrides;
    text that is not a JSON object names the column, the row and the value."""
    df = _table()
    base = df["controller"] == "afsmc"
    df["params"] = df["params"].where(~base, np.nan)  # the baseline's cells missing
    assert ri.intervention_labels(df) == ["afsmc Ĝ(0)=G(q(0))"]
    assert gp.initial_gain_of(df[base]) == "origin"
    assert gp.initial_gain_of(df[df["controller"] == "afsmc Ĝ(0)=G(q(0))"]) == "measured"
    assert first_params(df[base].assign(params=None)) == {}
    assert first_params(df[base].assign(params="")) == {}
    assert first_params(df[base].assign(params=pd.NA)) == {}
    runs = df[base].assign(params="initial_gain=measured")
    with pytest.raises(ValueError, match=r"column 'params', row 0: 'initial_gain=measured' is not"):
        gp.initial_gain_of(runs)
    with pytest.raises(ValueError, match=r"row 0: '\[1\]' is a JSON list, not an object"):
        first_params(runs.assign(params="[1]"))
    with pytest.raises(ValueError, match=r"row 0: .*3\)? \(int64\) is not JSON text"):
        first_params(runs.assign(params=3))


def test_outcomes_rescued_and_new_failures_match_the_construction() -> None:
    df = _table()
    grid = ri.compare_outcomes(df, "afsmc Ĝ(0)=G(q(0))")
    outcome = {(r.q1_0, r.q2_0): r.outcome for r in grid.itertuples()}
    rescued = FAIL_BASE - FAIL_MEASURED
    assert {k for k, v in outcome.items() if v == "rescued"} == rescued
    assert {k for k, v in outcome.items() if v == "new failure"} == FAIL_MEASURED - FAIL_BASE
    assert {k for k, v in outcome.items() if v == "still failing"} == FAIL_BASE & FAIL_MEASURED
    table = ri.intervention_table(df)
    assert table is not None
    row = table.rows[0]
    assert row[2:4] == [str(len(FAIL_BASE)), str(len(rescued))]
    assert row[-1] == str(len(FAIL_MEASURED - FAIL_BASE))
    # the nearest failures, by ‖q(0)‖₂: every one with ‖q(0)‖₂ < 0.6√2 is rescued
    nearest = sum(math.hypot(*k) < 0.6 * math.sqrt(2) - 1e-9 for k in FAIL_BASE)
    assert row[-2] == str(nearest)
    sentence = ri.intervention_sentence(df)
    assert sentence is not None
    assert f"rescues {len(rescued)} of afsmc's {len(FAIL_BASE)} failures" in sentence
    assert f"all {nearest} nearest the origin" in sentence
    assert "fails at 1 grid point where afsmc succeeds" in sentence
    assert ri.intervention_figure(df) is not None


def test_the_intervention_caption_names_the_counts_the_panels_write_in(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    drawn: list[str] = []
    embed = ri.embed

    def keep_texts(fig, *args):
        drawn.extend(text.get_text() for ax in fig.axes for text in ax.texts)
        return embed(fig, *args)

    monkeypatch.setattr(ri, "embed", keep_texts)
    figure = ri.intervention_figure(_table())
    assert figure is not None
    rescued = len(FAIL_BASE - FAIL_MEASURED)
    assert f"{rescued} rescued\n{len(FAIL_MEASURED - FAIL_BASE)} new failures" in drawn
    assert "written in each panel: its numbers of rescued points and of new failure points." in (
        figure.caption
    )
    assert "first and the last" not in figure.caption


def test_predictors_at_t0_follow_each_controllers_start() -> None:
    result = ResultSet(Path("."), _table())  # no time series on disk
    grid = gp.predictor_grid(result, "afsmc")
    assert not grid.has_series
    t = grid.table.set_index(["q1_0", "q2_0"])
    for (a, b), row in t.iterrows():
        assert row["lambda_0"] == pytest.approx(lambda_min(a, b), abs=1e-12)
        assert row["norm2"] == pytest.approx(math.hypot(a, b))
    assert t["lambda_early"].isna().all()
    measured = gp.predictor_grid(result, "afsmc Ĝ(0)=G(q(0))")
    np.testing.assert_allclose(measured.table["lambda_0"], 1.0, rtol=0, atol=1e-12)
    scores = gp.predictor_scores(measured)
    assert scores["lambda_0"][0] == 0.5  # constant: no information
    assert math.isnan(scores["lambda_early"][0])
    # failures on the square's rim: the ∞-norm separates them perfectly
    assert gp.predictor_scores(grid)["norminf"] == (1.0, 0.0)
    text = gp.predictor_table(gp.predictor_grids(result)).note
    assert "no time series stored" in text
    assert "no trajectory predictor" in gp.predictor_sentence(grid)


def test_trajectory_predictors_use_the_window_before_the_first_fall() -> None:
    result = _Series(Path("."), _table())
    grid = gp.predictor_grid(result, "afsmc")
    assert grid.has_series
    first_fall = min(0.3 + abs(a) for a, _ in FAIL_BASE)
    assert grid.early == pytest.approx(max(t for t in np.arange(0, 2, 0.1) if t < first_fall))
    row = grid.table.set_index(["q1_0", "q2_0"]).loc[(0.6, 0.3)]  # fails at 0.9 s
    series = result.timeseries("afsmc-0.6-0.3")
    assert series is not None
    lam = [lambda_min(a, b) for a, b in zip(series["q1"], series["q2"], strict=True)]
    early = series["time"] < first_fall
    assert row["lambda_early"] == pytest.approx(min(np.array(lam)[early]), abs=1e-12)
    assert row["lambda_run"] == pytest.approx(min(lam), abs=1e-12)
    assert row["lambda_run"] < row["lambda_early"]  # the fall drives λ_min down
    assert grid.max_drift_all == pytest.approx(1e-4)
    assert 0 < grid.drift_bound <= grid.drift_bound_all < 1e-3
    sentence = gp.predictor_sentence(grid)
    assert f"up to t = {grid.early:.1f} s" in sentence
    scores = gp.predictor_scores(grid)
    assert f"whole run {scores['lambda_run'][0]:.4f}" in sentence
