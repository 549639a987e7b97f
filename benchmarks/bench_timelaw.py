"""Time-law benchmark: on the paths planned for both whiteboard examples, toppra's time-optimal law against the
CasADi law under every limit.

For each example and seed it plans once, then reports T* (toppra, same path, torque and velocity limits), T (the
time law), the solve times of toppra and CasADi, and the ratio of the largest torque step between consecutive
output samples of toppra's law to that of the time law. Medians over the seeds close the table. With each row go
the largest acceleration, jerk and torque rate at the output samples of the joined trajectory over their limits
(the robot model's, recomputed from the samples: finite differences of q-ddot and the torques, the first and last
samples of each motion included), which the law holds. `held` is, over the segments with a speed target, the
smallest fraction of a segment's length over which the tool speed is within 1 % of its target, recomputed from the
trajectory as written to trajectory.csv (|J(q) q-dot| of its q and q-dot columns). Last, the cyclic example is timed
on one plan at each of `--rates` (250, 500, 1000, 4000 Hz): its duration at each, and the spread in periods of the
coarsest rate.

    python benchmarks/bench_timelaw.py [--seeds 5] [--methods dynamic kinematic] [--json out.json]
        [--rates 250 500 1000 4000] [--cyclic cyclic_circle]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

from tcmpc.backends.csv_ import read_csv, write_csv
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


def held_from_csv(cell, tr) -> float:
    """The smallest fraction of a target segment's length over which the tool speed is within 1 % of its target,
    from the q and q-dot columns of trajectory.csv (nan without targets). An interval between two samples on the
    segment counts, with its length in s, where both its ends are within 1 %."""
    targets = [(k, seg.speed.target) for k, seg in enumerate(cell.task.task.path) if seg.speed and seg.speed.target]
    if not targets:
        return float("nan")
    with tempfile.TemporaryDirectory() as folder:
        write_csv(tr, Path(folder))
        names, values = read_csv(Path(folder) / "trajectory.csv")
    joints = cell.robot.joint_names
    q = values[:, [names.index(f"q_{j}") for j in joints]]
    qd = values[:, [names.index(f"qd_{j}") for j in joints]]
    s = values[:, names.index("s")]
    model, data = cell.robot.full_model, cell.robot.full_model.createData()
    fractions = []
    for k, target in targets:
        rows = np.flatnonzero(tr.segment == k)
        speed = np.array(
            [
                np.linalg.norm(
                    pin.computeFrameJacobian(model, data, q[r], cell.robot.full_tip_frame, pin.LOCAL_WORLD_ALIGNED)[:3]
                    @ qd[r]
                )
                for r in rows
            ]
        )
        held = np.abs(speed - target) <= 0.01 * target
        ds = np.abs(np.diff(s[rows]))
        fractions.append(float(ds[held[1:] & held[:-1]].sum() / ds.sum()))
    return min(fractions)


def rate_table(name: str, rates: list[float]) -> list[dict]:
    """The example timed on one plan (its own method, seed 0) at each output rate: duration [s] and CPU time [s]."""
    task, _ = lint_file(str(EXAMPLES / f"{name}.yaml"))
    cell = build_workcell(task)
    plan = plan_task(cell, 0)
    rows = []
    for rate in rates:
        started = time.process_time()
        timed = time_task(cell, plan, rate=rate)
        rows.append({"example": name, "rate": rate, "T": timed.duration, "cpu": time.process_time() - started})
        print(f"{name:<22}{rate:>8g} Hz  T = {timed.duration:.4f} s  (time law CPU {rows[-1]['cpu']:.2f} s)")
    durations = [r["T"] for r in rows]
    coarsest = 1.0 / min(rates)
    print(
        f"{name}: durations spread {max(durations) - min(durations):.4f} s = "
        f"{(max(durations) - min(durations)) / coarsest:.2f} periods at {min(rates):g} Hz"
    )
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--methods", nargs="+", default=["dynamic", "kinematic"])
    parser.add_argument("--examples", nargs="+", default=["whiteboard_smooth", "whiteboard_nonsmooth"])
    parser.add_argument("--json", type=Path)
    parser.add_argument("--rates", nargs="*", type=float, default=[250.0, 500.0, 1000.0, 4000.0])
    parser.add_argument("--cyclic", default="cyclic_circle")
    args = parser.parse_args(argv)
    rows = []
    print(
        f"{'example':<22}{'method':<10}{'seed':>4}{'pieces':>7}{'T* [s]':>9}{'T [s]':>9}{'T/T*':>8}"
        f"{'toppra [s]':>11}{'casadi [s]':>11}{'step ratio':>11}{'acc':>7}{'jerk':>7}{'rate':>7}{'held':>7}"
    )
    for name in args.examples:
        task, diagnostics = lint_file(str(EXAMPLES / f"{name}.yaml"))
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
                pieces = [p for sp in smooth.subproblems for p in sp.pieces]
                t_star = sum(p.time_optimal for p in pieces)
                t = sum(p.duration for p in pieces)
                row = {
                    "example": name,
                    "method": method,
                    "seed": seed,
                    "pieces": len(pieces),
                    "T_star": t_star,
                    "T": t,
                    "ratio": t / t_star,
                    "toppra_time": sum(p.toppra_time for p in pieces),
                    "casadi_time": sum(p.casadi_time for p in pieces),
                    "time_law_time": elapsed,
                    "step_ratio": largest_step(reference, cell.robot) / largest_step(smooth, cell.robot),
                }
                joined = join(smooth, cell.robot)
                row["acceleration_ratio"], row["jerk_ratio"], row["torque_rate_ratio"] = rate_ratios(cell, joined)
                row["held"] = held_from_csv(cell, joined)
                rows.append(row)
                print(
                    f"{name:<22}{method:<10}{seed:>4}{row['pieces']:>7}{t_star:>9.3f}{t:>9.3f}{row['ratio']:>8.4f}"
                    f"{row['toppra_time']:>11.3f}{row['casadi_time']:>11.3f}"
                    f"{row['step_ratio']:>11.1f}{row['acceleration_ratio']:>7.2f}{row['jerk_ratio']:>7.2f}"
                    f"{row['torque_rate_ratio']:>7.2f}{row['held']:>7.3f}"
                )
    keys = ("ratio", "step_ratio", "toppra_time", "casadi_time", "time_law_time")
    for key in (*keys, "acceleration_ratio", "jerk_ratio", "torque_rate_ratio", "held"):
        values = [r[key] for r in rows if not np.isnan(r[key])]
        if values:
            print(f"median {key}: {statistics.median(values):.4f} (min {min(values):.4f}, max {max(values):.4f})")
    rates = rate_table(args.cyclic, args.rates) if args.rates else []
    if args.json:
        args.json.write_text(json.dumps({"runs": rows, "rates": rates}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
