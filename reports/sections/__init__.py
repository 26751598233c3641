"""The report's sections and the blocks they are made of, one module per section or block."""

__all__: list[str] = []
