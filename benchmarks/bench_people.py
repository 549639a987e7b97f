"""People in the cell: what the separation costs in time and what it buys in approach speed.

Builds a task with its people and the same task without them (their `humans:` removed), and reports for each: the
duration, CPU time of the build, whether the certificate passed, and per person the largest speed of a robot body
towards the person while that body is within --within metres of them (measured on both trajectories against the
people's bodies at the samples' times), the smallest distance and the smallest margin above S_p.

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
from tcmpc.errors import TcmpcError
from tcmpc.join import join
from tcmpc.model.workcell import build_workcell
from tcmpc.plan.driver import plan_task
from tcmpc.task.loader import load_task
from tcmpc.timelaw.law import time_task
from tcmpc.verify import certify

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _timed(task, seed: int):
    """The workcell, trajectory and certificate of a task, and the CPU time they took [s]."""
    started = time.process_time()
    cell = build_workcell(task)
    plan = plan_task(cell, seed)
    if not plan.ok:
        raise TcmpcError(f"no plan: {plan.failed.message}")
    trajectory = join(time_task(cell, plan), cell.robot)
    certificate = certify(cell, trajectory)
    return cell, trajectory, certificate, time.process_time() - started


def measure(path: Path, seed: int, within: float) -> dict:
    task, diagnostics = load_task(path)
    assert task is not None, diagnostics
    bare = dataclasses.replace(task, scene=dataclasses.replace(task.scene, humans=()))
    cell, trajectory, certificate, cpu = _timed(task, seed)
    _, bare_trajectory, bare_certificate, bare_cpu = _timed(bare, seed)
    people = {}
    for person in cell.scene.people:
        people[person.name] = {
            "approach_with": fastest_approach(cell, trajectory, person.name, within),
            "approach_without": fastest_approach(cell, bare_trajectory, person.name, within),
            **certificate.people.get(person.name, {}),
        }
    return {
        "task": path.name,
        "seed": seed,
        "duration_with": trajectory.duration,
        "duration_without": bare_trajectory.duration,
        "cpu_with": cpu,
        "cpu_without": bare_cpu,
        "passed_with": certificate.passed,
        "passed_without_people": bare_certificate.passed,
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
                f"{row['duration_without']:.3f} s without ({row['duration_with'] / row['duration_without']:.2f}x); "
                f"CPU {row['cpu_with']:.1f} / {row['cpu_without']:.1f} s; certificate "
                f"{'passed' if row['passed_with'] else 'FAILED'}"
            )
            for name, p in row["people"].items():
                print(
                    f"  {name}: fastest approach within {args.within:g} m {p['approach_with']:.3f} m/s with, "
                    f"{p['approach_without']:.3f} m/s without; closest {p.get('separation_min', float('nan')):.3f} m, "
                    f"least margin {p.get('margin_min', float('nan')) * 1000:.0f} mm"
                )
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2) + "\n")


if __name__ == "__main__":
    main()
