"""Figures, comparison tables, rendered reports; the CLI lives at the top of this layer."""
