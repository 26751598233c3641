"""Plants: the contract a plant meets, the registry, and the built-in plants."""
