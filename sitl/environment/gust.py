"""The discrete gust's shape: MIL-F-8785C's "1 - cosine" gust, in time.

MIL-F-8785C (section 3.7.2.4) gives the discrete gust as v(x) = (Vm / 2) (1 - cos(pi x / dm))
over its rise distance 0 <= x <= dm and Vm beyond it. A vehicle crossing the gust front at a
ground speed sees it rise over dm / V seconds; here that rise time is given directly, so the
gust grows as (1 - cos(pi t / rise_s)) / 2 from its start, holds, and falls mirror-wise over
the last rise_s seconds before its end. A rise time of 0 is a step.
"""

from __future__ import annotations

import math


def gust_factor(since_start_s: float, until_end_s: float, rise_s: float) -> float:
    """0..1: the fraction of the full gust at since_start_s after its start and until_end_s
    before its end (math.inf: no end). Outside [start, end) it is 0."""
    if since_start_s < 0.0 or until_end_s <= 0.0:
        return 0.0
    edge_s = min(since_start_s, until_end_s)
    if rise_s <= 0.0 or edge_s >= rise_s:
        return 1.0
    return 0.5 * (1.0 - math.cos(math.pi * edge_s / rise_s))
