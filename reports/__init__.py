"""Reports of a study: figures, tables, HTML and PDF, and metric threshold checks.

``afsmc-study report`` (:mod:`cli.report`) calls :mod:`reports.report_command`
(:func:`build_report`), ``afsmc-study check`` (:mod:`cli.check`) :mod:`reports.check`, and
``afsmc-study paper`` :mod:`reports.paper_figures`; the rest are the pieces they assemble:
:mod:`reports.data` (results folders), :mod:`reports.style` (one look per controller),
:mod:`reports.figures`, :mod:`reports.tracking` (the paper's Fig. 4–7), :mod:`reports.tables`,
:mod:`reports.heatmaps`, :mod:`reports.roa`, :mod:`reports.chattering`,
:mod:`reports.adaptation` and :mod:`reports.sweep`, :mod:`reports.failures`,
:mod:`reports.provenance`, :mod:`reports.html`, :mod:`reports.pdf` and
:mod:`reports.thresholds`. Nothing is imported here, so that ``reports.style`` stays light.
"""

__all__: list[str] = []
