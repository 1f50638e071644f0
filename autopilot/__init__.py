"""The flight stack, one subpackage per stage of a lockstep iteration: hil (the simulator link),
estimator, control (with allocation), commander, navigator, mavlink (the protocol), params;
app.py runs the loop (clock.py, warmup.py, wiring.py around it)."""
from autopilot.kernel_cache import guard_kernels as _guard_kernels

_guard_kernels()
