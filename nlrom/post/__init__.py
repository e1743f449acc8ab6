"""Post-processing toolkit of the lumped models (figures, Lyapunov exponents)."""
