"""Time-law benchmark: on the paths planned for both whiteboard examples, toppra's time-optimal law against the
CasADi smoothed law.

For each example and seed it plans once, then reports T* (toppra, same path, same limits), T (smoothed, default
smoothing) and T at smoothing 0, the solve times of toppra and CasADi, and the ratio of the largest torque step
between consecutive output samples of toppra's law to that of the smoothed law. Medians over the seeds close the
table. With each row go the largest acceleration, jerk and torque rate at the output samples of the joined
trajectory over their limits (the robot model's, recomputed from the samples: finite differences of q-ddot and
the torques, the first and last samples of each motion included); `--law rate_limited` times the paths with the
law that holds them.

    python benchmarks/bench_timelaw.py [--seeds 5] [--methods dynamic kinematic] [--law rate_limited] [--json out.json]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from tcmpc.join import join
from tcmpc.lint.driver import lint_file
from tcmpc.model.workcell import build_workcell
from tcmpc.plan.driver import plan_task
from tcmpc.timelaw.law import time_task

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def largest_step(timed, robot) -> float:
    """The largest torque step between two consecutive output samples of the joined trajectory [Nm]."""
    return float(np.abs(np.diff(join(timed, robot).tau, axis=0)).max())


def rate_ratios(cell, tr) -> tuple[float, float, float]:
    """The largest |q-ddot|, |jerk| and |torque rate| over their limits at the samples of a joined trajectory."""
    acceleration, jerk, torque_rate = cell.limits.rates_along(np.maximum(tr.segment, 0))
    active, dt = cell.robot.active_index, np.diff(tr.t)[:, None]
    qdd = tr.qdd[:, active]
    return (
        float(np.max(np.abs(qdd) / acceleration)),
        float(np.max(np.abs(np.diff(qdd, axis=0)) / dt / jerk[1:])),
        float(np.max(np.abs(np.diff(tr.tau, axis=0)) / dt / torque_rate[1:])),
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--methods", nargs="+", default=["dynamic", "kinematic"])
    parser.add_argument("--examples", nargs="+", default=["whiteboard_smooth", "whiteboard_nonsmooth"])
    parser.add_argument("--law", choices=["smoothed", "rate_limited"], default="smoothed")
    parser.add_argument("--json", type=Path)
    args = parser.parse_args(argv)
    rows = []
    print(
        f"{'example':<22}{'method':<10}{'seed':>4}{'pieces':>7}{'T* [s]':>9}{'T [s]':>9}{'T/T*':>8}{'T0/T*':>8}"
        f"{'toppra [s]':>11}{'casadi [s]':>11}{'step ratio':>11}{'acc':>7}{'jerk':>7}{'rate':>7}"
    )
    for name in args.examples:
        task, diagnostics = lint_file(str(EXAMPLES / f"{name}.yaml"))
        task = dataclasses.replace(task, time_law=dataclasses.replace(task.time_law, law=args.law))
        cell = build_workcell(task)
        for method in args.methods:
            for seed in range(args.seeds):
                plan = plan_task(cell, seed, method=method)
                if not plan.ok:
                    print(f"{name:<22}{method:<10}{seed:>4}  no plan: {plan.failed.message}")
                    continue
                reference = time_task(cell, plan, reference_only=True)
                started = time.perf_counter()
                smooth = time_task(cell, plan)
                elapsed = time.perf_counter() - started
                optimal = time_task(cell, plan, smoothing=0.0)
                pieces = [p for sp in smooth.subproblems for p in sp.pieces]
                t_star = sum(p.time_optimal for p in pieces)
                t = sum(p.duration for p in pieces)
                t0 = sum(p.duration for sp in optimal.subproblems for p in sp.pieces)
                row = {
                    "example": name,
                    "method": method,
                    "seed": seed,
                    "pieces": len(pieces),
                    "T_star": t_star,
                    "T": t,
                    "ratio": t / t_star,
                    "ratio_smoothing_0": t0 / t_star,
                    "toppra_time": sum(p.toppra_time for p in pieces),
                    "casadi_time": sum(p.casadi_time for p in pieces),
                    "time_law_time": elapsed,
                    "step_ratio": largest_step(reference, cell.robot) / largest_step(smooth, cell.robot),
                }
                row["acceleration_ratio"], row["jerk_ratio"], row["torque_rate_ratio"] = rate_ratios(
                    cell, join(smooth, cell.robot)
                )
                rows.append(row)
                print(
                    f"{name:<22}{method:<10}{seed:>4}{row['pieces']:>7}{t_star:>9.3f}{t:>9.3f}{row['ratio']:>8.4f}"
                    f"{row['ratio_smoothing_0']:>8.4f}{row['toppra_time']:>11.3f}{row['casadi_time']:>11.3f}"
                    f"{row['step_ratio']:>11.1f}{row['acceleration_ratio']:>7.2f}{row['jerk_ratio']:>7.2f}"
                    f"{row['torque_rate_ratio']:>7.2f}"
                )
    keys = ("ratio", "ratio_smoothing_0", "step_ratio", "toppra_time", "casadi_time", "time_law_time")
    for key in (*keys, "acceleration_ratio", "jerk_ratio", "torque_rate_ratio"):
        values = [r[key] for r in rows]
        print(f"median {key}: {statistics.median(values):.4f} (min {min(values):.4f}, max {max(values):.4f})")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
