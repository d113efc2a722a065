"""BLAS on one thread while a photo is matched (issue 20), for callers of the library.

The matcher's products are small (a level's candidates by the ten terms of a pixel model by ~700
points; 3 x 3 rotations by the chart points). Waking a BLAS thread pool for them costs more than it
gains, and on a machine shared with other work it costs far more: on the 2-core test machine, with
one other process running, the search of a photo took 0.22-0.30 s in place of 0.025 s
(docs/measurements.md, session 11). The command line sets ``OPENBLAS_NUM_THREADS=1`` before numpy
loads (:func:`shoreviz.cli.one_blas_thread`); a program that imports the library has loaded numpy
already, so :func:`blas_on_one_thread` limits the pool at run time, with threadpoolctl (the
standard tool for it, BSD-3-Clause), and restores it after. The results are the same
(``correct()`` on 12 bench photos, every field to the bit, with and without the limit).
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator

_USER_CHOICE = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "OMP_NUM_THREADS")


@contextlib.contextmanager
def blas_on_one_thread() -> Iterator[None]:
    """Within the block, BLAS runs on one thread; unless the user chose a number of threads
    (``OPENBLAS_NUM_THREADS``, ``MKL_NUM_THREADS`` or ``OMP_NUM_THREADS`` set), which stands.
    Usable as a decorator. The BLAS libraries are looked up at each entry (about 1 ms): a library
    loaded since the last call is limited too."""
    if any(os.environ.get(v) for v in _USER_CHOICE):
        yield
        return
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        yield
