"""Automata: deterministic Rabin automata, HOA v1, minimisation, and LTL-to-DRA translation
(our own translator, Spot as an optional backend)."""
