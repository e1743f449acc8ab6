"""Craig-Bampton reduction at N mesh positions, MoGeSeC auxiliary nodes, state transfer, ROM file."""
