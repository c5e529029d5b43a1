"""Helpers of build_fmu.py: the variable table, modelDescription.xml and the FMU's documentation."""
