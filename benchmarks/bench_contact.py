"""The tool at the contact: largest tool tilt and deepest tool penetration on the contact samples, per plan.

For each example, method and seed 0..N-1: plan as a build does, and (with --certify) time, join and certify the
plan (nothing is exported); then on every sample of a contact segment (the planned path's integration steps, or
with --certify the 1 kHz trajectory's samples) the tilt of the tool's axis from the surface's inward normal [deg]
and the depth of the tool's collision shape in the surface's obstacle [mm], both read the certificate's way
(forward kinematics; python-fcl). Reports per example and method: plans found (or certified), and the median and
max over the seeds of each plan's largest tilt and depth, with the CPU time (planning, and with --certify the time
law and the certificate).

    python benchmarks/bench_contact.py [--seeds 10] [--methods kinematic dynamic] [--examples ...] [--certify]
        [--task other.yaml ...] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from pathlib import Path

import fcl
import numpy as np
import pinocchio as pin

from tcmpc.join import join
from tcmpc.lint.driver import lint_file
from tcmpc.model.robot import TOOL_BODY, body_labels
from tcmpc.model.workcell import build_workcell
from tcmpc.plan.driver import plan, plan_options
from tcmpc.timelaw.law import time_task
from tcmpc.timelaw.reference import TimeLawInfeasible
from tcmpc.verify import certify
from tcmpc.verify.clearance import _obstacle_shape, _robot_shape
from tcmpc.verify.contact_depth import penetration_depth

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def contact_figures(cell, q_active: np.ndarray, segments: np.ndarray, t: np.ndarray) -> tuple[float, float]:
    """The largest tilt from the inward normal [deg] and the deepest tool penetration [m] over the samples (q [rad],
    shape (n, nq); segment index and time [s] per sample) that lie on a contact segment."""
    robot = cell.robot
    body = robot.geometry.geometryObjects[body_labels(robot).index(TOOL_BODY)]
    tool = fcl.CollisionObject(_robot_shape(body.geometry))
    obstacles = {o.name: o for o in cell.scene.obstacles}
    data = robot.model.createData()
    worst_tilt, worst_depth = 0.0, 0.0
    for k in range(len(q_active)):
        segment = int(segments[k])
        contact = cell.task.task.path[segment].contact if segment >= 0 else None
        if contact is None:
            continue
        surface = cell.scene.surfaces[contact]
        pin.framesForwardKinematics(robot.model, data, q_active[k])
        z = data.oMf[robot.tip_frame].rotation[:, 2]
        worst_tilt = max(worst_tilt, math.degrees(math.acos(float(np.clip(-z @ surface.normal, -1, 1)))))
        M = data.oMi[body.parentJoint] * body.placement
        tool.setTransform(fcl.Transform(M.rotation, M.translation))
        obstacle = obstacles[surface.obstacle]
        B = obstacle.placement(float(t[k]))
        board = fcl.CollisionObject(_obstacle_shape(obstacle), fcl.Transform(B.rotation, B.translation))
        worst_depth = max(worst_depth, penetration_depth(tool, board))
    return worst_tilt, worst_depth


def _planned_samples(cell, planned) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The planned paths' samples of every subproblem: q [rad], segment, time [s] (the planner's)."""
    paths = [r.path for r in planned.results]
    s = np.concatenate([p.s for p in paths])
    q = np.concatenate([p.q for p in paths])
    t = np.concatenate([p.t for p in paths])
    segments = cell.path.segment_index(s)  # at a junction, the segment that starts there
    return q, segments, t


def run(cell, method: str, seed: int, time_limit: float | None, certified: bool) -> dict:
    started = time.process_time()
    planned = plan(cell, plan_options(cell, seed, method=method, time_limit=time_limit))
    out: dict = {"seed": seed, "planned": planned.ok}
    if not planned.ok:
        out["message"] = planned.failed.message
    elif not certified:
        tilt, depth = contact_figures(cell, *_planned_samples(cell, planned))
        out.update(tilt_deg=tilt, depth_mm=depth * 1e3)
    else:
        try:
            trajectory = join(time_task(cell, planned), cell.robot)
        except TimeLawInfeasible as exc:
            out["message"] = f"time law: {exc}"
        else:
            certificate = certify(cell, trajectory)
            q = trajectory.q[:, cell.robot.active_index]
            tilt, depth = contact_figures(cell, q, trajectory.segment, trajectory.t)
            out.update(
                certified=certificate.passed,
                failures=[f.message for f in certificate.failures],
                tilt_deg=tilt,
                depth_mm=depth * 1e3,
            )
    out["cpu_s"] = time.process_time() - started
    return out


def _spread(values: list[float]) -> str:
    return f"median {statistics.median(values):.2f}, max {max(values):.2f}" if values else "none"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--methods", nargs="+", default=["kinematic", "dynamic"])
    parser.add_argument("--examples", nargs="*", default=["whiteboard_smooth", "whiteboard_nonsmooth"])
    parser.add_argument("--task", nargs="*", default=[], type=Path, help="other task files to measure as well")
    parser.add_argument("--time-limit", type=float, default=None, help="planning time limit per task [s]")
    parser.add_argument(
        "--certify", action="store_true", help="time, join and certify each plan and measure its 1 kHz trajectory"
    )
    parser.add_argument("--json", type=Path)
    parser.add_argument("--per-run", action="store_true", help="print every run")
    args = parser.parse_args(argv)
    report: dict = {}
    for path in [EXAMPLES / f"{name}.yaml" for name in args.examples] + list(args.task):
        task, diagnostics = lint_file(str(path))
        assert task is not None and not diagnostics, [str(d) for d in diagnostics]
        cell = build_workcell(task)
        print(f"{path.stem}:")
        report[path.stem] = {}
        for method in args.methods:
            runs = [run(cell, method, seed, args.time_limit, args.certify) for seed in range(args.seeds)]
            report[path.stem][method] = runs
            done = [r for r in runs if "tilt_deg" in r]
            solved = sum(bool(r.get("certified")) if args.certify else r["planned"] for r in runs)
            tilts, depths = _spread([r["tilt_deg"] for r in done]), _spread([r["depth_mm"] for r in done])
            print(
                f"  {method:<9} {solved}/{len(runs)} {'certified' if args.certify else 'planned'}; "
                f"largest tilt [deg] {tilts}; deepest tool [mm] "
                f"{depths}; CPU median {statistics.median(r['cpu_s'] for r in runs):.1f} s"
            )
            for r in runs:
                if args.per_run or not r.get("certified", r["planned"]):
                    figures = f"tilt {r['tilt_deg']:.2f} deg, depth {r['depth_mm']:.3f} mm" if "tilt_deg" in r else ""
                    print(f"    seed {r['seed']}: {figures} {r.get('message', '')} {'; '.join(r.get('failures', []))}")
    if args.json:
        args.json.write_text(json.dumps(report, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
