"""flexbase: train."""
