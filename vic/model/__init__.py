"""The WAM as vic models it: its robot description (robot.py, the URDF), the URDF parsed into a chain, and CasADi functions built from it."""
