"""The FMU side: building the FMU, the fmpy co-simulation master, SSP export, model descriptions."""
