"""Run ``afsmc-study`` with a full disk from the N-th write on: ``full_disk.py PATTERN N ARGS``.

Every atomic write ends with :func:`os.replace`; from the N-th one whose target contains
PATTERN on, the parent process (not the pool's workers) gets ``ENOSPC``, as from a disk that
fills up during the study. The rest of the command line is ``afsmc-study``'s.
"""

from __future__ import annotations

import errno
import os
import sys
from typing import Any


def main() -> None:
    """Install the fault, then run the command as the ``afsmc-study`` executable does."""
    pattern, first = sys.argv[1], int(sys.argv[2])
    del sys.argv[1:3]
    parent, seen = os.getpid(), [0]
    replace = os.replace

    def full(src: Any, dst: Any, *args: Any, **kwargs: Any) -> None:
        if os.getpid() == parent and pattern in os.fspath(dst):
            seen[0] += 1
            if seen[0] >= first:
                os.unlink(src)
                raise OSError(errno.ENOSPC, "No space left on device", os.fspath(dst))
        replace(src, dst, *args, **kwargs)

    os.replace = full  # type: ignore[assignment]
    from afsmc_study.main import console

    sys.argv[0] = "afsmc-study"
    console()


if __name__ == "__main__":
    main()
