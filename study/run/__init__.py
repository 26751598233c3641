"""Running a study: the runner, where runs execute (backends, a dask scheduler), one run's
execution, interrupts, and the paper's §6 case.
"""

__all__: list[str] = []
