"""study.tune.sensitivity: every searched parameter of the bundled tune configs matters.

The check flags the AFSMC's adaptation_scale (so it can fail) and none of the bundled
dimensions (the slow lane evaluates both bundled configs, about 10 s).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from afsmc_study.main import main
from study.tune.config import load_tune_config, parse_tune_config
from study.tune.sensitivity import inert_dimensions

ADAPTATION = """
[tune]
base = "smoke"
T = 1.0
tail_start = 0.5
seeds = [1]
budget_controller = "afsmc"

[train]
disturbance = [{ label = "step", kind = "step", amplitude = [0.2, 0.2], t_on = 0.2 }]
initial_angles = [[0.2, 0.2]]

[validation]
initial_angles = [[0.1, -0.2]]

[test]
initial_angles = [[-0.2, 0.3]]

[[controllers]]
name = "afsmc"
[controllers.space]
alpha1 = { low = 0.5, high = 10.0, log = true }
adaptation_scale = { low = 0.1, high = 100.0, log = true }
"""


def test_the_inert_adaptation_scale_is_flagged_and_alpha1_is_not(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    path = tmp_path / "a.toml"
    path.write_text(ADAPTATION, encoding="utf-8")
    monkeypatch.chdir(tmp_path)
    assert main(["tune", str(path), "--check-dimensions"]) == 1
    assert not (tmp_path / "results").exists()  # tunes nothing
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("afsmc.alpha1 [0.5, 10]: tail RMS ")
    assert lines[0].endswith(" ok")
    assert lines[1].startswith("afsmc.adaptation_scale [0.1, 100]: ")
    assert lines[1].endswith(" INERT")
    assert lines[2].startswith("1 inert dimension(s)")
    with pytest.raises(ValueError, match=r"tolerance: got 0, expected a number in \(0, 1\)"):
        inert_dimensions(parse_tune_config(ADAPTATION, file="a.toml"), tolerance=0)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["tune-smoke", "tune"])
def test_every_bundled_dimension_changes_the_training_objectives(name: str) -> None:
    config = load_tune_config(name)
    assert inert_dimensions(config) == []
    searched = {(c.entry.label, d.name) for c in config.controllers for d in c.space}
    assert ("afsmc", "adaptation_scale") not in searched
