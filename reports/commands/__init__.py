"""One module per CLI subcommand; each defines ``run(args) -> int``."""
