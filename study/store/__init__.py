"""The results folder: runs stored by chunk with their series packs and index, the consolidated
table, the manifest, fingerprints, provenance, the folder's lock and its limits.
"""

__all__: list[str] = []
