"""The controller: the contract with its C (the FMU's variables and shared numbers), its torque laws (CasADi), the code generator and the FMU export."""
