"""The controller: its torque law (CasADi), its FMI variables, and the FMU export."""
