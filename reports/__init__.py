"""Reports of a study: figures, tables, HTML and PDF, and metric threshold checks.

One sub-package per concern, each importing only those below it (tests/test_layering.py):
:mod:`reports.data` (a results folder as the report reads it), :mod:`reports.render` (numbers,
figures, tables, HTML, PDF and their layout checks), :mod:`reports.stats` (paired statistics
over independent units), :mod:`reports.sections` (one module per section or block),
:mod:`reports.check` (``afsmc-study check``: thresholds) and, on top, :mod:`reports.assemble`
(the report, the findings block, the paper's figures). :mod:`reports.style` (one look per
controller) sits below them all. ``afsmc-study report`` (:mod:`afsmc_study.report`) calls
:func:`reports.assemble.report.build_report`, ``afsmc-study check`` (:mod:`afsmc_study.check`)
:mod:`reports.check.folder`, and ``afsmc-study paper``
:mod:`reports.assemble.paper_figures`. Nothing is imported here, so that ``reports.style``
stays light.
"""

__all__: list[str] = []
