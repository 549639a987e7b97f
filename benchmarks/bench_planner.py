"""Planning benchmark: both whiteboard examples, each planner, seeds 0..N-1.

Reports, per example and method, the success count and the median / p90 / max planning time over the seeds, and
the naive baseline's outcome for comparison (it is deterministic: one run).

    python benchmarks/bench_planner.py [--seeds 20] [--methods kinematic dynamic] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path

import numpy as np

from tcmpc.lint.driver import lint_file
from tcmpc.model.workcell import build_workcell
from tcmpc.plan.driver import plan_task

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--methods", nargs="+", default=["kinematic", "dynamic"])
    parser.add_argument("--examples", nargs="+", default=["whiteboard_smooth", "whiteboard_nonsmooth"])
    parser.add_argument("--json", type=Path)
    args = parser.parse_args(argv)
    report = {}
    for name in args.examples:
        task, diagnostics = lint_file(str(EXAMPLES / f"{name}.yaml"))
        assert task is not None and not diagnostics, diagnostics
        cell = build_workcell(task)
        naive = plan_task(cell, 0, method="naive")
        print(f"{name}: naive baseline: {'ok' if naive.ok else naive.failed.message}")
        report[name] = {"naive": naive.ok, "naive_message": naive.failed.message if naive.failed else ""}
        for method in args.methods:
            times, vertices, failures = [], [], []
            for seed in range(args.seeds):
                plan = plan_task(cell, seed, method=method)
                times.append(plan.planning_time)
                vertices.append(plan.vertices)
                if not plan.ok:
                    failures.append((seed, plan.failed.message))
            ok = args.seeds - len(failures)
            p90 = float(np.percentile(times, 90))
            print(
                f"  {method:<9} {ok}/{args.seeds} solved, planning time median {statistics.median(times):.2f} s, "
                f"p90 {p90:.2f} s, max {max(times):.2f} s, vertices median {statistics.median(vertices):.0f}"
            )
            for seed, message in failures:
                print(f"    seed {seed}: {message}")
            report[name][method] = {
                "solved": ok,
                "seeds": args.seeds,
                "median_s": statistics.median(times),
                "p90_s": p90,
                "max_s": max(times),
                "times_s": times,
            }
    if args.json:
        args.json.write_text(json.dumps(report, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
