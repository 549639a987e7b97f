"""Time-law benchmark: whatever time law is in place, measured from the trajectory as written to trajectory.csv.

For every example, seed and planner method that applies (kinematic and dynamic; a cyclic task has no dynamic
planner that closes its cycle), the task is planned, timed (CPU time of the time law alone), joined and written as
the plan folder writes trajectory.csv, and read back. From the CSV's columns, at every output sample, the first and
last of each motion included:

- the largest |q-dot| over the velocity limit less the task's velocity margin, |tau| over the torque limit less the
  torque margin, |q-ddot| (the larger of the column and the finite difference of q-dot) over the acceleration
  limit, the finite differences of q-ddot and tau over the jerk and torque-rate limits (the robot model's limits
  with the segment's scales; at a junction of segments the stricter of the two);
- T/T*_toppra, the motion's duration (the sum of its pieces) over toppra's time-optimal one on the same paths;
- with --reference, T/T*_smooth (`tcmpc.timelaw.transcription`: the minimum time under every limit), of the
  motion and of the whole task (dwells and moves as built);
- `held`: over the segments with a speed target, the smallest fraction of a segment's length over which the tool
  speed |J(q) q-dot| is within 1 % of its target.

Then the cyclic example(s) are timed on one plan (seed 0) at each of --rates: their durations, and the spread in
periods of the coarsest rate. The table ends with the medians and the properties, each PASS or FAIL; the exit
code is 1 when one fails: every ratio to a limit <= 1, T/T*_smooth <= 1.02 (with --reference), held >= 0.9, the
cyclic durations within one period of the coarsest rate of each other, the median time-law CPU time of each
example <= 1.5 s. With moving obstacles the time law also waits for them, which T*_smooth does not know of.

    python benchmarks/bench_timelaw.py [--seeds 10] [--methods kinematic dynamic] [--examples NAME ...]
        [--reference] [--rates 250 500 1000 4000] [--cyclic cyclic_circle] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from tcmpc.backends.csv_ import read_csv, write_csv
from tcmpc.compliance import compliant_references
from tcmpc.errors import TcmpcError
from tcmpc.join import join
from tcmpc.lint.driver import lint_file
from tcmpc.model.workcell import Workcell, build_workcell
from tcmpc.plan.driver import plan_task
from tcmpc.threads import single_threaded
from tcmpc.timelaw.law import TimedTask, time_task

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
#: The properties the benchmark checks.
RATIO_BOUND = 1.0 + 1e-9
REFERENCE_BOUND = 1.02
HELD_BOUND = 0.9
CPU_BOUND = 1.5
HOLD_BAND = 0.01


@dataclass(frozen=True)
class Csv:
    """The columns of a trajectory.csv: times [s], s [m], and q, q-dot, q-ddot, tau of every joint."""

    t: np.ndarray
    s: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray


def written_csv(cell: Workcell, trajectory) -> Csv:
    """The trajectory written to trajectory.csv as a plan folder holds it, and read back."""
    with tempfile.TemporaryDirectory() as folder:
        write_csv(trajectory, Path(folder))
        names, values = read_csv(Path(folder) / "trajectory.csv")
    joints = cell.robot.joint_names

    def block(prefix: str) -> np.ndarray:
        return values[:, [names.index(f"{prefix}_{j}") for j in joints]]

    return Csv(
        values[:, names.index("time")], values[:, names.index("s")], *(block(p) for p in ("q", "qd", "qdd", "tau"))
    )


def _limits_at(cell: Workcell, s: np.ndarray) -> tuple[np.ndarray, ...]:
    """Velocity, torque, acceleration, jerk and torque-rate limits at each sample's s: at a junction of segments the
    stricter of the two; velocity and torque less the task's margins."""
    margin_v, margin_t = cell.task.time_law.velocity_margin, cell.task.time_law.torque_margin
    out = []
    for side in (-1e-9, 1e-9):
        segments = cell.path.segment_index(np.clip(s + side, 0.0, cell.path.length))
        velocity, torque = cell.limits.along(segments)
        out.append((velocity * (1 - margin_v), torque * (1 - margin_t), *cell.limits.rates_along(segments)))
    return tuple(np.minimum(a, b) for a, b in zip(*out))


def limit_ratios(cell: Workcell, csv: Csv) -> dict[str, float]:
    """The largest ratio of each quantity to its limit over the samples (rates between consecutive samples, against
    the stricter limit of the two)."""
    velocity, torque, acceleration, jerk, torque_rate = _limits_at(cell, csv.s)
    active = cell.robot.active_index
    dt = np.diff(csv.t)[:, None]
    qd, qdd = csv.qd[:, active], csv.qdd[:, active]
    fd_acceleration = np.abs(np.diff(qd, axis=0)) / dt
    pair = np.minimum(acceleration[1:], acceleration[:-1])
    return {
        "velocity": float(np.max(np.abs(qd) / velocity)),
        "torque": float(np.max(np.abs(csv.tau) / torque)),
        "acceleration": max(float(np.max(np.abs(qdd) / acceleration)), float(np.max(fd_acceleration / pair))),
        "jerk": float(np.max(np.abs(np.diff(qdd, axis=0)) / dt / np.minimum(jerk[1:], jerk[:-1]))),
        "torque_rate": float(
            np.max(np.abs(np.diff(csv.tau, axis=0)) / dt / np.minimum(torque_rate[1:], torque_rate[:-1]))
        ),
    }


def held_fraction(cell: Workcell, csv: Csv) -> float:
    """The smallest fraction of a target segment's length over which the tool speed is within 1 % of its target (nan
    without targets). An interval between two samples on the segment counts, with its length in s, where both its
    ends are within 1 %."""
    targets = [(k, seg.speed.target) for k, seg in enumerate(cell.task.task.path) if seg.speed and seg.speed.target]
    if not targets:
        return float("nan")
    model, data, tip = cell.robot.full_model, cell.robot.full_model.createData(), cell.robot.full_tip_frame
    segments = cell.path.segment_index(csv.s)
    fractions = []
    for k, target in targets:
        rows = np.flatnonzero(segments == k)
        if len(rows) < 2:
            continue
        speed = np.array(
            [
                np.linalg.norm(
                    pin.computeFrameJacobian(model, data, csv.q[r], tip, pin.LOCAL_WORLD_ALIGNED)[:3] @ csv.qd[r]
                )
                for r in rows
            ]
        )
        held = np.abs(speed - target) <= HOLD_BAND * target
        ds = np.abs(np.diff(csv.s[rows]))
        fractions.append(float(ds[held[1:] & held[:-1]].sum() / max(ds.sum(), 1e-300)))
    return min(fractions) if fractions else float("nan")


def _pieces(timed: TimedTask) -> tuple[float, float]:
    """The motion's duration (its pieces') and toppra's time-optimal one [s]."""
    pieces = [p for sp in timed.subproblems for p in sp.pieces]
    return sum(p.duration for p in pieces), sum(p.time_optimal for p in pieces)


@dataclass
class Run:
    """One example, method and seed: its figures, or why it has none."""

    example: str
    method: str
    seed: int
    figures: dict[str, float] = field(default_factory=dict)
    failure: str | None = None
    #: With --reference, per piece: the law's duration and T*_smooth [s], the transcription's grids and T on each.
    pieces: list[dict] = field(default_factory=list)


def run_one(cell: Workcell, name: str, method: str, seed: int, reference: bool) -> Run | None:
    """Plan, time and measure one run (None: the method does not apply to the task)."""
    run = Run(name, method, seed)
    plan = plan_task(cell, seed, method=method)
    if not plan.ok:
        message = plan.failed.message if plan.failed is not None else "no plan"
        if "cyclic tasks are planned by" in message:
            return None
        run.failure = f"no plan: {message.splitlines()[0]}"
        return run
    started = time.process_time()
    try:
        timed = time_task(cell, plan)
    except TcmpcError as exc:
        run.failure = f"time law: {str(exc).splitlines()[0]}"
        return run
    cpu = time.process_time() - started
    csv = written_csv(cell, compliant_references(cell, join(timed, cell.robot)))
    motion, toppra = _pieces(timed)
    run.figures = {**limit_ratios(cell, csv), "T": float(csv.t[-1]), "T_motion": motion, "cpu": cpu}
    run.figures["T/T*toppra"] = motion / toppra
    run.figures["held"] = held_fraction(cell, csv)
    if reference:
        from tcmpc.timelaw.transcription import task_reference

        started = time.process_time()
        smooth = task_reference(cell, plan, timed)
        run.figures["reference_cpu"] = time.process_time() - started
        smooth_motion = sum(r.duration for refs in smooth.pieces for r in refs)
        run.figures["T/T*smooth"] = motion / smooth_motion
        run.figures["task T/T*smooth"] = float(csv.t[-1]) / smooth.duration
        run.figures["reference_grid"] = max(r.grid for refs in smooth.pieces for r in refs)
        # 1 when every piece's T*_smooth changed by less than 0.1 % on the last refinement of its grid.
        run.figures["reference_converged"] = float(all(r.converged for refs in smooth.pieces for r in refs))
        laws = [p for sp in timed.subproblems for p in sp.pieces]
        references = [r for refs in smooth.pieces for r in refs]
        run.pieces = [
            {
                "T": law.duration,
                "T*smooth": r.duration,
                "T*toppra": law.time_optimal,
                "grids": [list(g) for g in r.history],
            }
            for law, r in zip(laws, references)
        ]
    return run


COLUMNS = ("velocity", "torque", "acceleration", "jerk", "torque_rate", "T/T*toppra", "T/T*smooth", "held", "cpu")


def _row(run: Run) -> str:
    head = f"{run.example:<24}{run.method:<10}{run.seed:>4}"
    if run.failure is not None:
        return f"{head}  {run.failure}"
    cells = [f"{run.figures.get(c, float('nan')):>13.4f}" for c in COLUMNS]
    return head + f"{run.figures['T']:>9.3f}" + "".join(cells)


def rate_table(name: str, rates: list[float]) -> tuple[list[dict], float]:
    """The example timed on one plan (its own method, seed 0) at each output rate; the spread of its durations in
    periods of the coarsest rate."""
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
    spread = (max(durations) - min(durations)) * min(rates)
    print(
        f"{name}: durations spread {max(durations) - min(durations):.4f} s = {spread:.2f} periods at {min(rates):g} Hz"
    )
    return rows, spread


def _properties(runs: list[Run], spreads: dict[str, float], reference: bool) -> list[tuple[str, bool, str]]:
    """Each property: its name, whether it holds, the figure that says so."""
    measured = [r for r in runs if r.failure is None]
    out = [("every run timed", all(r.failure is None for r in runs), f"{len(measured)} of {len(runs)}")] if runs else []
    for key in ("velocity", "torque", "acceleration", "jerk", "torque_rate") if measured else ():
        worst = max(r.figures[key] for r in measured)
        out.append((f"{key} <= limit at every sample", worst <= RATIO_BOUND, f"largest ratio {worst:.4f}"))
    if reference and measured:
        worst = max(r.figures["T/T*smooth"] for r in measured)
        out.append((f"T <= {REFERENCE_BOUND} T*_smooth", worst <= REFERENCE_BOUND, f"largest {worst:.4f}"))
    held = [r.figures["held"] for r in measured if not np.isnan(r.figures["held"])]
    if held:
        out.append((f"targets held >= {HELD_BOUND:.0%}", min(held) >= HELD_BOUND, f"smallest {min(held):.3f}"))
    for name, spread in spreads.items():
        out.append((f"{name}: durations within one period", spread <= 1.0 + 1e-9, f"{spread:.2f} periods"))
    for example in sorted({r.example for r in measured}):
        cpu = statistics.median(r.figures["cpu"] for r in measured if r.example == example)
        out.append((f"{example}: time law CPU <= {CPU_BOUND} s (median)", cpu <= CPU_BOUND, f"{cpu:.2f} s"))
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10, help="seeds 0 .. N-1 (default 10)")
    parser.add_argument("--methods", nargs="+", default=["kinematic", "dynamic"])
    parser.add_argument("--examples", nargs="*", default=sorted(p.stem for p in EXAMPLES.glob("*.yaml")))
    parser.add_argument("--reference", action="store_true", help="also T*_smooth (slow)")
    parser.add_argument("--rates", nargs="*", type=float, default=[250.0, 500.0, 1000.0, 4000.0])
    parser.add_argument("--cyclic", nargs="*", default=["cyclic_circle"])
    parser.add_argument("--json", type=Path)
    args = parser.parse_args(argv)
    single_threaded()
    print(f"{'example':<24}{'method':<10}{'seed':>4}{'T [s]':>9}" + "".join(f"{c:>13}" for c in COLUMNS))
    runs: list[Run] = []
    for name in args.examples:
        task, _ = lint_file(str(EXAMPLES / f"{name}.yaml"))
        cell = build_workcell(task)
        for method in args.methods:
            for seed in range(args.seeds):
                run = run_one(cell, name, method, seed, args.reference)
                if run is None:
                    print(f"{name:<24}{method:<10}  does not apply")
                    break
                runs.append(run)
                print(_row(run), flush=True)
                if run.pieces:
                    ratios = " ".join(f"{p['T'] / p['T*smooth']:.4f}" for p in run.pieces)
                    print(f"{'':<38}pieces' T/T*_smooth: {ratios}", flush=True)
    measured = [r for r in runs if r.failure is None]
    for key in (*COLUMNS, "task T/T*smooth", "reference_cpu", "reference_grid", "reference_converged"):
        values = [r.figures[key] for r in measured if key in r.figures and not np.isnan(r.figures[key])]
        if values:
            print(f"median {key}: {statistics.median(values):.4f} (min {min(values):.4f}, max {max(values):.4f})")
    rates, spreads = [], {}
    if args.rates:
        for name in args.cyclic:
            rows, spreads[name] = rate_table(name, args.rates)
            rates += rows
    properties = _properties(runs, spreads, args.reference)
    for name, holds, figure in properties:
        print(f"{'PASS' if holds else 'FAIL'}  {name}: {figure}")
    if args.json:
        records = [
            {
                "example": r.example,
                "method": r.method,
                "seed": r.seed,
                "failure": r.failure,
                **r.figures,
                "pieces": r.pieces,
            }
            for r in runs
        ]
        args.json.write_text(json.dumps({"runs": records, "rates": rates}, indent=2))
    return 0 if all(holds for _, holds, _ in properties) else 1


if __name__ == "__main__":
    sys.exit(main())
