"""Replays of logged runs: animations and an interactive page (under construction)."""
