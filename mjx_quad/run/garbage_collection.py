"""Python's cycle collector, set for a process that traces JAX programs.

Tracing makes millions of short-lived objects, so at CPython's default thresholds the collector
runs thousands of times per trace, each pass walking the heap of imported modules and cached
jaxprs: about a quarter of a trace's time here (a tiny `python -m mjx_quad.train` run on a 2-core
CPU took 45 s at the defaults and 38 s with `collect_less_often`). Nothing the package computes
depends on when garbage goes; only the memory held between passes grows, by a few MB.
"""

import gc

THRESHOLDS = (70_000, 50, 100)  # CPython 3.11's defaults: (700, 10, 10)


def collect_less_often() -> None:
    """Run the youngest generation's collection once per 70 000 net allocations, and the older
    generations' as rarely; for entry points, never from library code a notebook imports."""
    gc.set_threshold(*THRESHOLDS)
