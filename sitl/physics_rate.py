"""The simulator's default physics rate (`sitl run --physics-hz`): the loop integrates the dynamics
in this many substeps per second of sim time, a multiple of the 250 Hz sensor rate. A module of
its own so that the command line reads it without importing the numba kernels."""

DEFAULT_PHYSICS_HZ = 1000
