"""The designed experiment: a validated config expanded into the ordered list of runs."""

__all__: list[str] = []
