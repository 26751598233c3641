"""One closed-loop simulation and what is computed from it: the simulator, its result, the
metrics, the stored series, the learning metrics, and the python-control interoperability.
"""

__all__: list[str] = []
