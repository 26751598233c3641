"""Paired statistics over the independent units of a study: units, condition groups, paired
comparisons and ratios, performance profiles.
"""

__all__: list[str] = []
