"""The bundled robot descriptions (package data): ROTTO and the thesis's small models,
generated from parameters.toml by ``rotto urdf``."""
