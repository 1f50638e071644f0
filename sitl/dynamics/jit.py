"""Numba options shared by every physics kernel: cached to disk, strict IEEE arithmetic."""

JIT = dict(cache=True, fastmath=False, error_model="numpy")
