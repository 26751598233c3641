"""Plant-side signals: the reference r(t), torque disturbances d(t), counter-based random numbers.

Below the controllers and the plant layer, so the plant's python-control model and the contract
checks use the real signals.
"""

__all__: list[str] = []
