"""Laban Movement Analysis: intensity features, classification, interpolation (dissertation ch. 7)."""
