"""Demonstrations: recorded TCP trajectories on disk, and the synthetic give-water set."""
