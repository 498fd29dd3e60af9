"""The location of an optimum over a swept parameter, with its interval (under construction)."""
