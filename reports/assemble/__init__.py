"""What is built from the sections: the report (HTML and PDF), its scope, the parallel build,
the README's findings block and the paper's figures.
"""

__all__: list[str] = []
