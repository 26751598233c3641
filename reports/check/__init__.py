"""``afsmc-study check``: metric thresholds, the per-study threshold files and the check of a
results folder against them.
"""

__all__: list[str] = []
