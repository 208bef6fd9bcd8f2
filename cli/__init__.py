"""The vic-run command line."""
