"""Study configs: the TOML files, their schema and validation, the ``[axes]``, ``[[controllers]]``,
``[report]`` and ``[sampling]`` tables.

Below the simulation and the runner: nothing here runs a study.
"""

__all__: list[str] = []
