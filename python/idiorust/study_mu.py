"""The stall mu optimum study (under construction)."""
