"""nlrom: nonlinear dynamics of gear pairs."""
__version__ = "0.1.0"
