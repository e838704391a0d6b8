"""Studies on real data, as library functions the CLI calls (``habsom uci``)."""
