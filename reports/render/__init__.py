"""How the report is drawn and written: numbers, figures, tables, HTML, PDF and the layout checks
of a drawn figure and a laid-out page.
"""

__all__: list[str] = []
