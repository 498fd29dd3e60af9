"""``idiorust study``: robustness, mechanisms and maze-family studies (under construction)."""
