"""vic: variable impedance control learned from demonstration, tested in co-simulation."""

__version__ = "0.1.0"
