"""NL-ROM dynamics: numba Newmark stepper with contact loss and vibro-impacts, manoeuvres, results."""
