"""Chunks of a batch evaluated in threads: numpy releases the GIL inside its loops, so chunks of
vehicles run on every core. Results come back in input order, so output never depends on timing."""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import TypeVar

T = TypeVar("T")


def in_parallel(work: Callable[[int], T], starts: Sequence[int]) -> list[T]:
    """``[work(s) for s in starts]``, run on up to one thread per core."""
    if len(starts) <= 1:
        return [work(s) for s in starts]
    with ThreadPoolExecutor(max_workers=min(os.cpu_count() or 1, len(starts))) as pool:
        return list(pool.map(work, starts))
