"""Builds run the numerical libraries single-threaded, so their bytes do not depend on the machine's cores."""

from __future__ import annotations

import os
import subprocess
import sys

from tcmpc.threads import THREAD_VARIABLES


def test_after_single_threaded_every_loaded_thread_pool_has_one_thread():
    # In a fresh interpreter: the limit holds for the rest of a process, which the test process must not inherit.
    code = (
        "from tcmpc.threads import single_threaded; single_threaded()\n"
        "from threadpoolctl import threadpool_info\n"
        "import os\n"
        "pools = threadpool_info()\n"
        "assert pools, 'no BLAS thread pool found'\n"
        f"print(sorted({{p['num_threads'] for p in pools}}), [os.environ[v] for v in {THREAD_VARIABLES!r}])\n"
    )
    env = {k: v for k, v in os.environ.items() if k not in THREAD_VARIABLES}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True).stdout
    assert out.split() == ["[1]", "['1',", "'1',", "'1']"]
