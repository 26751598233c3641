"""Baseline controllers: model-based SMC, LQR, non-adaptive fuzzy SMC."""

__all__: list[str] = []
