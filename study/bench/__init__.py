"""``afsmc-study bench``: speed figures of the study engine, side by side with python-control."""

__all__: list[str] = []
