"""Run logs: MCAP files written during a co-simulation and read back for plots and comparison."""
