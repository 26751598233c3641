"""The results folder: one file per run, the consolidated table, the manifest, fingerprints,
provenance, the folder's lock and its limits.
"""

__all__: list[str] = []
