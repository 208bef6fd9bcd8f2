"""Comparison of logged runs against baselines: tolerance tubes, verdicts and reports."""
