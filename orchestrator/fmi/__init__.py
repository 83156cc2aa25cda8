"""Running FMUs: the fmpy co-simulation master (one session for FMI 2 and FMI 3), the stepping
loop, systems of connected FMUs, SSP export, model descriptions. Building them is
orchestrator.builds's."""
