"""Publication-quality figures (matplotlib, Agg-safe)."""
