"""Maintenance tools (the command reference of the docs, written from the parsers)."""
