"""Rendered animations of a logged run, replayed from the log alone (docs/render.md)."""
