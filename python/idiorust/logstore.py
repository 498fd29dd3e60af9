"""Per-iteration logs of many runs on disk: a directory of Parquet parts (under construction)."""
