"""The problem to solve: the objective (formula and DRA) of a model, the product game, and
strategies on it (validation and strategy files); :mod:`.example` builds the small product of
the evaluation doctests."""
