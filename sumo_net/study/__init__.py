"""Studies on top of the co-simulation: scenario files and their validation,
the registry of conditions, experiments, resumable sweeps, reports and the
command line. Nothing here calls SUMO itself; it runs SUMO only through
:func:`sumo_net.runtime.run`."""
