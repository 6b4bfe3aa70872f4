"""The scenario schema: YAML parsed once, at the boundary, into frozen pydantic models."""
