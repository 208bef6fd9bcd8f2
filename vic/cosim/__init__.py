"""Co-simulation: the controller FMU and the PyBullet plant coupled step by step, a row per step."""
