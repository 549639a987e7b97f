"""People in the cell: what the separation costs in time and what it buys in approach speed.

Plans and times a task with its people, times the same planned path without them (their `humans:` removed: the
time law's part), and plans and times the task without them (the planner may find another branch), and reports
for each: the duration, the CPU time, whether the certificate passed, and per person the largest speed of a robot
body towards the person while that body is within --within metres of them (measured on every trajectory against
the people's bodies at the samples' times), the smallest distance and the smallest margin above S_p.

    python benchmarks/bench_people.py [TASK ...] [--seeds 0 1] [--within 1.5] [--json out.json]

Without a task: examples/whiteboard_with_person.yaml.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

from tcmpc.backends.separation import fastest_approach
from tcmpc.compliance import compliant_references
from tcmpc.errors import TcmpcError
from tcmpc.join import join
from tcmpc.model.workcell import build_workcell
from tcmpc.plan.driver import plan_task
from tcmpc.task.loader import load_task
from tcmpc.timelaw.law import time_task
from tcmpc.verify import certify

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _timed(task, seed: int, plan=None):
    """The workcell, plan, trajectory and certificate of a task (planned unless `plan` is given), and the CPU time
    they took [s]."""
    started = time.process_time()
    cell = build_workcell(task)
    plan = plan_task(cell, seed) if plan is None else plan
    if not plan.ok:
        raise TcmpcError(f"no plan: {plan.failed.message}")
    # As a build exports it: with the compliant references (the certificate checks them).
    trajectory = compliant_references(cell, join(time_task(cell, plan), cell.robot))
    certificate = certify(cell, trajectory)
    return cell, plan, trajectory, certificate, time.process_time() - started


def measure(path: Path, seed: int, within: float) -> dict:
    task, diagnostics = load_task(path)
    assert task is not None, diagnostics
    bare = dataclasses.replace(task, scene=dataclasses.replace(task.scene, humans=()))
    cell, plan, trajectory, certificate, cpu = _timed(task, seed)
    _, _, same_path, _, same_cpu = _timed(bare, seed, plan)
    _, _, bare_trajectory, _, bare_cpu = _timed(bare, seed)
    people = {}
    for person in cell.scene.people:
        people[person.name] = {
            "approach_with": fastest_approach(cell, trajectory, person.name, within),
            "approach_same_path": fastest_approach(cell, same_path, person.name, within),
            "approach_without": fastest_approach(cell, bare_trajectory, person.name, within),
            **certificate.people.get(person.name, {}),
        }
    return {
        "task": path.name,
        "seed": seed,
        "duration_with": trajectory.duration,
        "duration_same_path": same_path.duration,
        "duration_without": bare_trajectory.duration,
        "cpu_with": cpu,
        "cpu_same_path": same_cpu,
        "cpu_without": bare_cpu,
        "passed_with": certificate.passed,
        "people": people,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("tasks", nargs="*", type=Path, default=[EXAMPLES / "whiteboard_with_person.yaml"])
    parser.add_argument("--seeds", nargs="+", type=int, default=[0])
    parser.add_argument("--within", type=float, default=1.5)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    rows = []
    for path in args.tasks:
        for seed in args.seeds:
            row = measure(path, seed, args.within)
            rows.append(row)
            print(
                f"{row['task']} seed {seed}: duration {row['duration_with']:.3f} s with people, "
                f"{row['duration_same_path']:.3f} s on the same path without them, {row['duration_without']:.3f} s "
                f"planned without them; CPU {row['cpu_with']:.1f} / {row['cpu_same_path']:.1f} / "
                f"{row['cpu_without']:.1f} s; certificate {'passed' if row['passed_with'] else 'FAILED'}"
            )
            for name, p in row["people"].items():
                print(
                    f"  {name}: fastest approach within {args.within:g} m {p['approach_with']:.3f} m/s with, "
                    f"{p['approach_same_path']:.3f} on the same path without, {p['approach_without']:.3f} planned "
                    f"without; closest {p.get('separation_min', float('nan')):.3f} m, least margin "
                    f"{p.get('margin_min', float('nan')) * 1000:.0f} mm"
                )
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2) + "\n")


if __name__ == "__main__":
    main()
