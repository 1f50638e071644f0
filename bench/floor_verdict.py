"""The closing lines every micro-bench prints: its figure as a ratio of the floor measured in
the same run, then PASS or FAIL against the bound (machines differ by 2-3x between sessions, so
the ratio is the figure that carries over)."""


def print_verdict(best_us: float, floor_us: float, bound_us: float, what: str, digits: int = 1,
                  target_us: float | None = None) -> int:
    """Print the ratio line and the verdict; the exit status: 0 within the bound, 1 beyond."""
    target = f"target {target_us:g} us, " if target_us is not None else ""
    print(f"ratio: {best_us / floor_us:.1f}x the floor; {target}bound {bound_us:g} us")
    ok = best_us < bound_us
    print(f"{'PASS' if ok else 'FAIL'}  {best_us:.{digits}f} us {'<' if ok else '>='} {bound_us:g} us per {what}")
    return 0 if ok else 1
