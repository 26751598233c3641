"""A results folder as the report sees it: the result set, the manifest, the control inputs'
units and the numbers a section computes itself, cached.
"""

__all__: list[str] = []
