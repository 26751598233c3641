"""``afsmc-study findings DIR [--check README]``: the README's findings block, from the numbers.

Prints :func:`reports.assemble.findings.findings_markdown` of a results folder, or with ``--check``
compares it with the block a README quotes (:func:`reports.assemble.findings.readme_block`).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from reports.assemble.findings import findings_markdown, readme_block

__all__ = ["configure", "execute"]


def configure(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``afsmc-study findings``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The parser of the ``findings`` sub-command, to which the arguments are added.
    """
    parser.add_argument("results", metavar="DIR", help="results folder (the default study's)")
    parser.add_argument(
        "--check",
        metavar="README",
        default=None,
        help="compare with the block of this README instead of printing; exit 1 on a difference",
    )


def execute(args: argparse.Namespace) -> int:
    """Print the block, or with ``--check`` compare it with a README's (0 same, 1 differs).

    Parameters
    ----------
    args : argparse.Namespace
        The arguments parsed by the parser :func:`configure` set up.

    Returns
    -------
    int
        The exit code: 0 after printing the block, or with ``--check`` when the README
        quotes the same block; 1 when it has none or quotes other figures.
    """
    block = findings_markdown(args.results)
    if args.check is None:
        print(block, end="")
        return 0
    study = block.splitlines()[0].removeprefix("<!-- findings:").split(":")[0]
    study = "default" if study.startswith("start") else study
    quoted = readme_block(Path(args.check).read_text(encoding="utf-8"), study)
    if quoted == block:
        print(f"{args.check}: the findings block matches {args.results}")
        return 0
    what = "has no findings block" if quoted is None else "quotes other figures"
    print(f"{args.check} {what}; regenerate it with: afsmc-study findings {args.results}")
    return 1
