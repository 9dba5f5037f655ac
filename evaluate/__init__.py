"""flexbase: evaluate."""
