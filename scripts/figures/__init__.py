"""Figures of the documentation (the landscape, the measurement room)."""
