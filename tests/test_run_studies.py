"""study.run.runner.run_studies: several studies as one stream of runs, each as it is alone."""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import pytest

from study.config.study_config import StudyConfig, parse_config
from study.design.scenarios import RunSpec
from study.errors import StudyInterruptedError, UsageError
from study.run import runner
from study.run.execution import execute_stored
from study.run.runner import StudyJob, StudySummary, run_studies, run_study
from study.store.folder import NONDETERMINISTIC_COLUMNS


def study(
    name: str, controllers: Sequence[str], angles: str = "[[0.2, 0.2], [0.1, -0.1]]"
) -> StudyConfig:
    """A small study of ``controllers`` on two masses and the given initial angles."""
    blocks = "".join(f'[[controllers]]\nname = "{c}"\n' for c in controllers)
    text = (
        f'[study]\nname = "{name}"\nseed = 5\n{blocks}'
        "[simulation]\nT = 0.3\nTs = 0.001\n"
        "[axes]\nmass = { m1 = [1.0, 2.0] }\n"
        f"initial_angles = {angles}\n"
        "[output]\nstore_every = 10\n"
    )
    return parse_config(text, file=f"{name}.toml")


def manifest(folder: Path) -> dict[str, Any]:
    return json.loads((folder / "manifest.json").read_text(encoding="utf-8"))


def in_order(
    order: Callable[[list[RunSpec]], list[RunSpec]],
    seen: list[tuple[RunSpec, bool]] | None = None,
    first_folder: Path | None = None,
    stop_after: int | None = None,
) -> Callable[..., int]:
    """A stand-in for run_specs: every run executed here, results handed over in ``order``;
    each hand-over records whether ``first_folder`` was complete then; after ``stop_after``
    results, Ctrl-C."""

    def fake(specs: Sequence[RunSpec], on_result: Any, **options: Any) -> int:
        for count, spec in enumerate(order(list(specs))):
            if stop_after is not None and count == stop_after:
                raise KeyboardInterrupt
            if seen is not None and first_folder is not None:
                done = (first_folder / "manifest.json").is_file() and manifest(first_folder)[
                    "complete"
                ]
                seen.append((spec, done))
            on_result(spec, *execute_stored(spec))
        return 0

    return fake


def test_two_studies_in_one_stream_make_what_each_makes_alone(tmp_path: Path) -> None:
    a, b = study("a", ["lqr", "smc"]), study("b", ["smc-boundary"], "[[0.3, 0.0]]")
    told: list[tuple[str, StudySummary]] = []
    summaries = run_studies(
        [StudyJob(a, tmp_path / "a"), StudyJob(b, tmp_path / "b")],
        jobs=2,
        progress=False,
        on_summary=lambda summary, config: told.append((config.name, summary)),
    )
    assert [name for name, _ in told] == ["a", "b"]
    assert [s for _, s in told] == summaries
    for config, summary in zip((a, b), summaries, strict=True):
        alone = run_study(config, tmp_path / f"{config.name}-alone", jobs=1, progress=False)
        assert summary.n_runs == alone.n_runs == summary.n_computed
        drop = list(NONDETERMINISTIC_COLUMNS)
        assert summary.table.drop(columns=drop).equals(alone.table.drop(columns=drop))
        record = manifest(summary.path)
        assert record["complete"] is True
        assert record["study"] == config.name
        assert record["wall_time"] == pytest.approx(summary.wall_time, abs=1e-3)
    again = run_studies(
        [StudyJob(a, tmp_path / "a"), StudyJob(b, tmp_path / "b")], jobs=2, progress=False
    )
    assert [s.n_skipped for s in again] == [s.n_runs for s in summaries]  # resumed: nothing to do


def test_a_study_is_finished_before_the_next_ones_results_are_stored(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    a, b = study("a", ["lqr"]), study("b", ["smc"])
    seen: list[tuple[RunSpec, bool]] = []
    monkeypatch.setattr(runner, "run_specs", in_order(lambda s: s, seen, tmp_path / "a"))
    run_studies([StudyJob(a, tmp_path / "a"), StudyJob(b, tmp_path / "b")], progress=False)
    n_a = len([spec for spec, _ in seen if spec.controller.name == "lqr"])
    assert [done for _, done in seen] == [False] * n_a + [True] * (len(seen) - n_a)


def test_studies_are_finished_in_order_whatever_the_order_of_their_results(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    a, b = study("a", ["lqr"]), study("b", ["smc"])
    monkeypatch.setattr(runner, "run_specs", in_order(lambda s: s[::-1]))  # b's results first
    told: list[str] = []
    summaries = run_studies(
        [StudyJob(a, tmp_path / "a"), StudyJob(b, tmp_path / "b")],
        progress=False,
        on_summary=lambda summary, config: told.append(config.name),
    )
    assert told == ["a", "b"]
    assert all(manifest(s.path)["complete"] for s in summaries)


def test_a_refused_folder_stops_the_command_before_anything_runs(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    other = study("other", ["lqr"], "[[0.1, 0.1]]")
    run_study(other, tmp_path / "b", jobs=1, progress=False)

    def no_runs(*args: Any, **kwargs: Any) -> int:
        raise AssertionError("runs started")

    monkeypatch.setattr(runner, "run_specs", no_runs)
    a, b = study("a", ["lqr"]), study("b", ["smc"])
    with pytest.raises(UsageError, match="holds study 'other'"):
        run_studies([StudyJob(a, tmp_path / "a"), StudyJob(b, tmp_path / "b")], progress=False)
    assert not (tmp_path / "a").exists()  # made by this command and left empty: removed
    assert manifest(tmp_path / "b")["study"] == "other"  # untouched


def test_an_interrupt_leaves_the_running_study_to_resume_and_the_later_ones_as_they_were(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    a, b = study("a", ["lqr", "smc"]), study("b", ["smc-boundary"])
    jobs = [StudyJob(a, tmp_path / "a"), StudyJob(b, tmp_path / "b")]
    monkeypatch.setattr(runner, "run_specs", in_order(lambda s: s, stop_after=3))
    with pytest.raises(StudyInterruptedError) as caught:
        run_studies(jobs, progress=False)
    assert (caught.value.done, caught.value.total) == (3, 8)
    assert manifest(tmp_path / "a")["complete"] is False  # the three runs are stored
    assert not (tmp_path / "b").exists()  # nothing of it ran: no folder left
    monkeypatch.undo()
    first, second = run_studies(jobs, jobs=1, progress=False)
    assert (first.n_skipped, first.n_computed) == (3, 5)
    assert (second.n_skipped, second.n_computed) == (0, 4)
    assert manifest(tmp_path / "a")["complete"]
    assert manifest(tmp_path / "b")["complete"]


def test_an_interrupt_leaves_a_later_study_that_had_runs_to_do_complete_as_it_was(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Its folder was complete for its earlier config: the command stopped before its turn,
    as the studies run one after the other used to leave it."""
    run_study(study("b", ["smc-boundary"]), tmp_path / "b", jobs=1, progress=False)
    a, b = study("a", ["lqr"]), study("b", ["smc-boundary", "lqr"])  # b: 4 runs more to do
    monkeypatch.setattr(runner, "run_specs", in_order(lambda s: s, stop_after=2))
    with pytest.raises(StudyInterruptedError):
        run_studies([StudyJob(a, tmp_path / "a"), StudyJob(b, tmp_path / "b")], progress=False)
    assert manifest(tmp_path / "a")["complete"] is False
    assert manifest(tmp_path / "b")["complete"] is True
