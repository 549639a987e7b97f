"""Fuzzing lint: mutated task files (tests/fuzzcases.py) through `lint_file`, in-process.

Prints the number of cases, the exceptions that escaped lint (with the first few tracebacks), the calls that took
longer than the limit and the slowest calls, each with the mutation that made it. Exit status 1 when an exception
escaped or a call ran over the limit.

    python benchmarks/fuzz_lint.py --count 10000 [--seed 0] [--limit 1.0] [--show 5]
    python benchmarks/fuzz_lint.py --count 10000 --seed 0 --cases 5465,5999 --repeat 3   # rerun cases alone
"""

from __future__ import annotations

import argparse
import signal
import sys
import tempfile
import time
import traceback
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from fuzzcases import cases, valid_task_files  # noqa: E402

from tcmpc.lint.driver import lint_file  # noqa: E402


class _Hang(Exception):
    """A call ran past --timeout; it is cut off so that the run goes on."""


def _cut_off(signum: int, frame: object) -> None:
    raise _Hang


def _warm_up() -> None:
    """Pay the one-time costs before anything is timed: every valid file linted once, and the import a spline
    path does on first use (scipy.interpolate), so that they are not counted as the time of the first case that
    needs them."""
    import scipy.interpolate  # noqa: F401

    for path in valid_task_files():
        lint_file(str(path))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=1000, help="number of mutated files")
    parser.add_argument("--seed", type=int, default=0, help="seed of the mutations")
    parser.add_argument("--limit", type=float, default=1.0, help="a call longer than this is reported [s]")
    parser.add_argument("--timeout", type=float, default=30.0, help="a call is cut off after this long [s]")
    parser.add_argument("--cases", default="", help="comma-separated case numbers: lint only these")
    parser.add_argument("--repeat", type=int, default=1, help="lint each case this often, keep the fastest time")
    parser.add_argument("--show", type=int, default=5, help="tracebacks and slow calls to print")
    args = parser.parse_args(argv)

    escaped: list[tuple[str, str]] = []
    timings: list[tuple[float, str]] = []
    no_diagnostic = 0
    only = {int(c) for c in args.cases.split(",") if c.strip()}
    _warm_up()
    signal.signal(signal.SIGALRM, _cut_off)
    with tempfile.TemporaryDirectory() as tmp:
        for index, case in enumerate(cases(args.count, args.seed)):
            if only and index not in only:
                continue
            path = Path(tmp) / case.source.name
            path.write_bytes(case.data)
            fastest = float("inf")
            for _ in range(args.repeat):
                started = time.perf_counter()
                signal.setitimer(signal.ITIMER_REAL, args.timeout)
                try:
                    task, diagnostics = lint_file(str(path))
                    no_diagnostic += task is None and not diagnostics
                except _Hang:
                    pass  # counted by its time
                except Exception:  # noqa: BLE001 -- what escapes is what this script counts
                    escaped.append((f"case {index} ({case})", traceback.format_exc()))
                finally:
                    signal.setitimer(signal.ITIMER_REAL, 0)
                fastest = min(fastest, time.perf_counter() - started)
            timings.append((fastest, f"case {index} ({case})"))
    slow = sorted((t for t in timings if t[0] > args.limit), reverse=True)
    print(f"cases: {len(timings)} (seed {args.seed})")
    print(f"exceptions escaping: {len(escaped)}")
    for what, tb in escaped[: args.show]:
        print(f"--- {what}\n{tb}")
    print(f"files refused without a diagnostic: {no_diagnostic}")
    print(f"calls over {args.limit:g} s: {len(slow)}")
    for seconds, what in slow[: args.show]:
        print(f"  {seconds:.2f} s  {what}")
    print("slowest calls:")
    for seconds, what in sorted(timings, reverse=True)[: args.show]:
        print(f"  {seconds:.3f} s  {what}")
    total = sum(t for t, _ in timings)
    print(f"total lint time: {total:.1f} s, mean {total / max(1, len(timings)) * 1000:.1f} ms")
    return 1 if escaped or slow or no_diagnostic else 0


if __name__ == "__main__":
    sys.exit(main())
