"""What each controller declares it is given, and the report's equal-information table."""

from __future__ import annotations

import pytest

from afsmc.information import INFORMATION_FIELDS, ControllerInformation
from afsmc.registry import available_controllers, make_controller
from reports.data.manifest import ControllerRecord
from reports.sections.information import information_table
from study.store.fingerprint import controller_part

BUILT_IN = ["afsmc", "fsmc", "lqr", "lqr-carriage", "smc", "smc-boundary", "smc-matched"]
BUILT_IN += ["smc-matched-boundary", "sta-smc", "afsmc-cl"]


@pytest.mark.parametrize("name", BUILT_IN)
def test_every_built_in_controller_declares_its_information(name: str) -> None:
    assert name in available_controllers()
    info = make_controller(name).information()
    assert isinstance(info, ControllerInformation)
    assert list(info.as_dict()) == list(INFORMATION_FIELDS)


def test_the_declaration_follows_the_parameters() -> None:
    family = make_controller("smc-matched-boundary").information()
    afsmc_only = make_controller("smc-matched-boundary", information="afsmc").information()
    given = make_controller("smc-matched-boundary", K=5.0).information()
    assert family is not None
    assert afsmc_only is not None
    assert given is not None
    assert "measured over the true plant family" in family.bounds
    assert "N·m" in family.disturbance
    assert afsmc_only.disturbance == "none"
    assert "measured" not in afsmc_only.bounds
    assert given.bounds.startswith("none")
    designed = make_controller("sta-smc").information()
    chosen = make_controller("sta-smc", k1=3.0, k2=4.0).information()
    assert designed is not None
    assert chosen is not None
    assert designed.bounds != chosen.bounds


def test_an_empty_field_is_refused() -> None:
    with pytest.raises(ValueError, match=r"ControllerInformation\.gain: got ''"):
        ControllerInformation("a", "", "c", "d", "e")


def test_the_fingerprint_part_records_the_declaration() -> None:
    part = controller_part(make_controller("lqr"))
    assert part["information"]["gain"] == "B_q = G(0), constant"


def test_the_table_has_one_row_per_distinct_declaration() -> None:
    lqr = make_controller("lqr").information()
    assert lqr is not None
    records = [
        ControllerRecord(
            "lqr R=0.1", "lqr", {}, {}, family="lqr (R)", swept=("R",), information=lqr.as_dict()
        ),
        ControllerRecord(
            "lqr R=1", "lqr", {}, {}, family="lqr (R)", swept=("R",), information=lqr.as_dict()
        ),
        ControllerRecord("plugin", "pd", {}, {}, information=None),
    ]
    table = information_table(records)
    assert [row[0] for row in table.rows] == ["lqr (R)", "plugin"]
    assert table.rows[1][1:] == ["not declared"] * len(INFORMATION_FIELDS)
