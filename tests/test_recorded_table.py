"""What counts as a table's record (study.store.recorded_table.is_record)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pandas as pd
import pytest

from study.store.recorded_table import (
    DamagedTableError,
    is_record,
    read_recorded_table,
    table_record,
    write_recorded_table,
)

RECORD = table_record("metrics.parquet", b"0123456789", 3)


def test_a_table_record_is_a_record() -> None:
    assert is_record(RECORD)
    assert is_record({**RECORD, "rows": 0, "bytes": 0})


@pytest.mark.parametrize(
    "changes",
    [
        {"file": None},  # ``file`` was never checked
        {"file": 3},
        {"rows": True},  # a bool is an int to Python, not to JSON
        {"bytes": False},
        {"rows": -1},
        {"bytes": 10.0},
        {"sha256": None},
    ],
    ids=repr,
)
def test_a_field_missing_or_of_another_type_is_no_record(changes: dict[str, Any]) -> None:
    record = {**RECORD, **changes}
    record = {key: value for key, value in record.items() if value is not None}
    assert not is_record(record)


def test_a_table_whose_record_has_a_bool_for_its_rows_is_read_as_unrecorded(
    tmp_path: Path,
) -> None:
    path = tmp_path / "t.parquet"
    record = write_recorded_table(path, pd.DataFrame({"a": [1.0]}))
    assert is_record(record)
    assert read_recorded_table(path, record, limit=10**6, fix="f", unrecorded="u").num_rows == 1
    with pytest.raises(DamagedTableError, match=rf"^{path}: no record: rerun"):
        read_recorded_table(
            path, {**record, "rows": True}, limit=10**6, fix="rerun", unrecorded="no record"
        )
