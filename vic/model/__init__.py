"""The symbolic Barrett WAM: the URDF parsed into a chain, CasADi functions built from it."""
