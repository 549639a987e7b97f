"""Batch build benchmark: 8 tasks built sequentially (`--jobs 1`) and on a pool (`--jobs N`), interleaved.

    python benchmarks/bench_batch.py [--rounds 3] [--jobs 2] [--formats csv,c] [--time-limit 900] [--keep DIR]

The tasks are four of the examples and four variants of them (benchmarks/tasks/: other paths, forces and seeds). Each
round runs both builds, alternating which goes first, as `python -m tcmpc build ... --no-cache` in a process of its
own, and measures its wall clock and its CPU time (its own and its workers'). Each build mode writes into the same
folder every round, so from the second round on the pool starts the tasks longest first by the build times the
first round recorded in the cache. After each round the two folders of every task must be byte-identical. The
planning time limit is raised (a plan does not depend on it unless it passes): on a loaded machine the tasks' own
limits pass, and a build that fails then says nothing about the pool.

Prints one row per round (wall times, their ratio, CPU times, the load average at the start) and the median ratio;
exits 1 when a folder differs or a build fails. On a shared machine the wall-clock ratio depends on the others'
load, and on Linux with autogroup scheduling (/proc/sys/kernel/sched_autogroup_enabled) the processes of one session
share one session's part of the cores: while other sessions keep every core busy, two workers get no more CPU
than one process would. So each round also gives the ratio the same builds would reach on free cores, from their
CPU times: each task's build CPU time (the pool's cache records it) scheduled on the workers in the order the pool
started them, each task on the first worker free, plus all the rest of the pool's CPU time (starting the workers,
reading the tasks, the cache) as if it were spent before any build, over the sequential build's CPU time.
"""

from __future__ import annotations

import argparse
import hashlib
import heapq
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
#: The four examples of the source document's experiments and four variants of them (other paths, forces, seeds).
EXAMPLES = ("cyclic_circle", "moving_obstacle", "whiteboard_nonsmooth", "whiteboard_smooth")
VARIANTS = sorted((ROOT / "benchmarks" / "tasks").glob("*.yaml"))
TASKS = [ROOT / "examples" / f"{name}.yaml" for name in EXAMPLES] + VARIANTS


def hashes(folder: Path) -> dict[str, str]:
    """sha256 of every file under `folder`, by relative path."""
    return {
        p.relative_to(folder).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


def build(out: Path, jobs: int, formats: str | None, time_limit: float) -> tuple[float, float]:
    """Build every task into `out` with `jobs` workers; (wall clock [s], CPU time of the build's processes [s])."""
    command = [sys.executable, "-m", "tcmpc", "build", *map(str, TASKS), "-o", str(out), "--jobs", str(jobs)]
    command += ["--no-cache", "-q", "--time-limit", f"{time_limit:g}"] + (["--formats", formats] if formats else [])
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    started = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True)
    wall = time.perf_counter() - started
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        sys.exit(f"tcmpc build --jobs {jobs} failed ({done.returncode}):\n{done.stdout}\n{done.stderr}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def makespan(seconds: list[float], workers: int) -> float:
    """When the last of these builds [s] ends, each started in this order on the first of `workers` free."""
    free = [0.0] * workers
    for length in seconds:
        heapq.heappush(free, heapq.heappop(free) + length)
    return max(free)


def free_core_ratio(pooled: Path, before: dict[str, float], pool_cpu: float, seq_cpu: float, workers: int) -> float:
    """The wall ratio on free cores, from CPU times (see the module's docstring); `before`: the cache's CPU times
    before the pool's build, by which it ordered the tasks."""
    from tcmpc import cache
    from tcmpc.batch import longest_first, plan_jobs

    spent = cache.cpu_times(cache.read(pooled))
    order = longest_first(plan_jobs(TASKS, pooled), before)
    builds = [spent[job.name] for job in order]
    return (makespan(builds, workers) + pool_cpu - sum(builds)) / seq_cpu


def identical(a: Path, b: Path) -> list[str]:
    """The plan folders (by task) whose files differ between the two outputs."""
    names = sorted(p.name for p in a.iterdir() if p.is_dir() and not p.name.startswith("."))
    return [name for name in names if hashes(a / name) != hashes(b / name)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--formats", default=None, help="--formats of the builds (default: the tasks' own)")
    parser.add_argument("--time-limit", type=float, default=900.0, help="--time-limit of the builds [s]")
    parser.add_argument("--keep", type=Path, default=None, help="build into this folder and keep it")
    args = parser.parse_args()
    assert len(TASKS) == 8, TASKS
    work = args.keep or Path(tempfile.mkdtemp(prefix="tcmpc-bench-batch-"))
    sequential, pooled = work / "sequential", work / f"jobs{args.jobs}"
    print(f"{len(TASKS)} tasks, --jobs 1 against --jobs {args.jobs}, {os.cpu_count()} cores, into {work}")
    header = ("round", "load", "seq wall", "pool wall", "ratio", "seq cpu", "pool cpu", "free-core ratio")
    print("  ".join(f"{h:>{w}}" for h, w in zip(header, (5, 5, 9, 9, 6, 8, 8, 15))))
    ratios: list[float] = []
    estimates: list[float] = []
    differing: set[str] = set()
    for k in range(args.rounds):
        load = os.getloadavg()[0]
        modes = [(sequential, 1), (pooled, args.jobs)]
        from tcmpc import cache

        before = cache.cpu_times(cache.read(pooled))
        times = {}
        for out, jobs in modes if k % 2 == 0 else modes[::-1]:
            times[jobs] = build(out, jobs, args.formats, args.time_limit)
        (seq_wall, seq_cpu), (pool_wall, pool_cpu) = times[1], times[args.jobs]
        ratios.append(pool_wall / seq_wall)
        estimates.append(free_core_ratio(pooled, before, pool_cpu, seq_cpu, args.jobs))
        differing |= set(identical(sequential, pooled))
        print(
            f"{k + 1:>5}  {load:>5.2f}  {seq_wall:>8.1f}s  {pool_wall:>8.1f}s  {ratios[-1]:>6.3f}  "
            f"{seq_cpu:>7.1f}s  {pool_cpu:>7.1f}s  {estimates[-1]:>15.3f}",
            flush=True,
        )
    print(f"median wall ratio --jobs {args.jobs} / --jobs 1: {statistics.median(ratios):.3f} over {args.rounds} rounds")
    print(f"median ratio on free cores, from the CPU times: {statistics.median(estimates):.3f}")
    print(f"load average at the end: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    if differing:
        sys.exit(f"plan folders differ between the builds: {', '.join(sorted(differing))}")
    print("every plan folder is byte-identical between the sequential and the pooled builds")


if __name__ == "__main__":
    main()
