"""Model-free minimax-Q on the product game (samples only)."""
