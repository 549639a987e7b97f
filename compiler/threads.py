"""One thread for the numerical libraries in every build.

The last digits of a plan depend on how many threads OpenBLAS (and OpenMP) use: a blocked matrix product sums in
another order with another thread count. A build must give the same bytes on a laptop, in a pool worker and on a
cluster worker, whatever their cores, so every build runs its libraries single-threaded; parallelism comes from
building several tasks at once (`--jobs`, `--scheduler`), where extra BLAS threads would only fight over the cores.
"""

from __future__ import annotations

import importlib
import os

#: The environment variables the BLAS and OpenMP runtimes read when they load.
THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def single_threaded() -> None:
    """Limit OpenBLAS, MKL and OpenMP to one thread in this process from now on, and in the processes it starts.

    The variables cover the runtimes loaded later (and child processes); threadpoolctl the ones already loaded
    (numpy's and scipy's OpenBLAS, which are loaded here first so that both are limited)."""
    for name in THREAD_VARIABLES:
        os.environ[name] = "1"
    for module in ("numpy", "scipy.linalg"):
        importlib.import_module(module)
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1)
