"""Finite elements: element kernels, assembly, central node, modal analysis."""
