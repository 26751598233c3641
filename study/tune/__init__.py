"""Equal-budget tuning: tune configs and their schema, the search, the choice rule, the Pareto
table, the sensitivity check and ``tuned.toml``.
"""

__all__: list[str] = []
