"""Wall time of the pipeline's named stages, through one context manager."""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager


class StageTimer:
    """Wall time of named stages: ``with timer("search"): ...``; ``timings_s`` holds them."""

    def __init__(self, timings_s: dict[str, float] | None = None):
        self.timings_s: dict[str, float] = {} if timings_s is None else timings_s

    @contextmanager
    def __call__(self, stage: str) -> Iterator[None]:
        """Time the block as ``stage``."""
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.timings_s[stage] = time.perf_counter() - t0
