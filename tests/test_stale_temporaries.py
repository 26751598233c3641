"""Which temporary files a store removes as it opens (study.store.lock)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from study.store.lock import remove_stale_temporaries


def _dead_pid() -> int:
    """The pid of a process that has ended (and been reaped)."""
    done = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"],
        check=True,
        capture_output=True,
        text=True,
    )
    return int(done.stdout)


def test_the_temporaries_no_live_writer_owns_are_removed_and_the_others_kept(
    tmp_path: Path,
) -> None:
    """Its summary said "whose process is dead"; it also removes this process's own (left by
    a write that failed before its move) and those without a pid, as the callers intend."""
    dead = tmp_path / f".runs.parquet.{_dead_pid()}.tmp"
    own = tmp_path / f".manifest.json.{os.getpid()}.tmp"
    no_pid = tmp_path / ".manifest.json.tmp"
    other = tmp_path / f".frontier-points.csv.{os.getppid()}.tmp"  # a live process's
    nested = tmp_path / "runs" / f".part.parquet.{os.getpid()}.tmp"
    plain = tmp_path / "manifest.json"
    nested.parent.mkdir()
    for file in (dead, own, no_pid, other, nested, plain):
        file.write_text("x", encoding="utf-8")
    assert remove_stale_temporaries(tmp_path) == 3
    assert not any(file.exists() for file in (dead, own, no_pid))
    assert all(file.exists() for file in (other, nested, plain))
    summary = " ".join((remove_stale_temporaries.__doc__ or "").split("\n\n")[0].split())
    assert "this process's own" in summary
    assert "no process id" in summary
