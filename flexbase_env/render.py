"""rgb_array rendering placeholder (replaced below)."""
