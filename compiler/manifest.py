"""plan.json: the manifest of a plan folder, readable by scripts that do not know tcmpc."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from tcmpc import __version__
from tcmpc.compliance import depths, standoffs
from tcmpc.model.limits import limits_record
from tcmpc.model.workcell import Workcell
from tcmpc.plan.driver import TaskPlan
from tcmpc.plan.result import describe_rejections
from tcmpc.summary import stops_record
from tcmpc.timelaw.law import TimedTask
from tcmpc.timelaw.speed import HELD_FRACTION, HOLD_BAND, held_targets, tip_speeds
from tcmpc.trajectory import Trajectory
from tcmpc.verify import Certificate
from tcmpc.verify.plan_file import FILE, FORMAT, TASK_COPY, expand_runs, read_manifest, sha256

if TYPE_CHECKING:
    from tcmpc.timelaw.transcription import TaskReference

__all__ = ["FILE", "FORMAT", "TASK_COPY", "expand_runs", "manifest", "read_manifest", "sha256", "write_manifest"]


def _runs(values: np.ndarray) -> list[list[int]]:
    """[[first row, last row, value], ...] for the runs of equal values."""
    out = []
    start = 0
    for k in range(1, len(values) + 1):
        if k == len(values) or values[k] != values[start]:
            out.append([int(start), int(k - 1), int(values[start])])
            start = k
    return out


def _tool_speed(cell: Workcell, tr: Trajectory) -> dict:
    """The segments' speed bounds and targets [m/s], the fastest the tip went on each (from the exported q, q-dot)
    and the fraction of each target's segment over which it was held within the band."""
    held = {h.segment: h.fraction for h in held_targets(cell.task, cell.robot, tr.s, tr.segment, tr.q, tr.qd)}
    speed = tip_speeds(cell.robot, tr.q, tr.qd)
    segments = []
    for k, seg in enumerate(cell.task.task.path):
        if seg.speed is None:
            continue
        rows = tr.segment == k
        entry: dict = {"segment": k + 1, "max": seg.speed.max, "target": seg.speed.target}
        entry["fastest"] = float(speed[rows].max()) if rows.any() else None
        if seg.speed.target is not None:
            entry["held_fraction"] = held.get(k)
        segments.append(entry)
    return {"band": HOLD_BAND, "held_fraction_required": HELD_FRACTION, "segments": segments}


def references_record(cell: Workcell, tr: Trajectory) -> dict:
    """How the exported references differ from the task's path: offset into the pressed surfaces as deep as they
    return f_d (the largest depth [m]), off them where the path arrives at zero force (the largest
    stand-off [m]), and tau with the surfaces' Coulomb friction."""
    depth = depths(cell, tr)
    offset = np.linalg.norm(depth, axis=1)
    standoff = np.linalg.norm(standoffs(cell, tr, depth), axis=1)
    mu = cell.forces.mu(tr.segment)
    return {
        "offset": bool(offset.max(initial=0.0) > 0.0),
        "max_offset": float(offset.max(initial=0.0)),
        "max_standoff": float(standoff.max(initial=0.0)),
        "friction_feed_forward": bool(np.any((mu > 0.0) & (np.linalg.norm(tr.force, axis=1) > 0.0))),
    }


def manifest(
    cell: Workcell,
    plan: TaskPlan,
    timed: TimedTask,
    tr: Trajectory,
    certificate: Certificate,
    columns: list,
    files: dict[str, str],
    task_sha256: str,
    planning_time: float | None,
    reference: TaskReference | None = None,
) -> dict:
    """The manifest's content (deterministic unless a planning time is recorded); with `reference`, T*_smooth of
    the task and of every piece (`reference_duration`)."""
    task, robot = cell.task, cell.robot
    subproblems = []
    smooth = reference.pieces if reference is not None else tuple(() for _ in timed.subproblems)
    for sub, result, timing, smooth_pieces in zip(cell.subproblems, plan.results, timed.subproblems, smooth):
        subproblems.append(
            {
                "index": sub.index + 1,
                "segments": [sub.first + 1, sub.last + 1],
                "s_start": sub.s_start,
                "s_end": sub.s_end,
                "duration": timing.duration,
                "time_optimal_duration": timing.time_optimal,
                "vertices": result.vertices,
                "edges_tried": result.edges_tried,
                "rejections": describe_rejections(result.rejections, 5),
                **({"separation": result.separation} if result.separation else {}),
                "pieces": [
                    {
                        "duration": p.duration,
                        "time_optimal_duration": p.time_optimal,
                        "law": p.law,
                        "grid": p.grid,
                        "ipopt_status": p.status,
                        **({"reference_duration": r.duration, "reference_grid": r.grid} if r is not None else {}),
                    }
                    for p, r in zip(timing.pieces, smooth_pieces or (None,) * len(timing.pieces))
                ],
            }
        )
    phases = []
    for k, label in enumerate(tr.phases):
        rows = np.flatnonzero(tr.phase == k)
        phases.append(
            {
                "label": label,
                "first_row": int(rows[0]),
                "last_row": int(rows[-1]),
                "start": float(tr.t[rows[0]]),
                "end": float(tr.t[rows[-1]]),
            }
        )
    return {
        "format": FORMAT,
        "tcmpc": __version__,
        "task": {"name": task.title, "file": TASK_COPY, "sha256": task_sha256},
        "seed": plan.seed,
        "robot": {
            "name": robot.name,
            "joints": list(robot.joint_names),
            "active_joints": list(robot.active_joints),
            "frozen": {name: float(robot.frozen_q[robot.joint_names.index(name)]) for name in task.robot.frozen},
        },
        "limits": limits_record(task, robot),
        "tool_speed": _tool_speed(cell, tr),
        "rate": tr.rate,
        "period": tr.period,
        "samples": len(tr),
        "duration": tr.duration,
        "time_optimal_duration": timed.time_optimal_duration,
        **({"reference_duration": reference.duration} if reference is not None else {}),
        "planner": {
            "method": plan.method,
            "seed": plan.seed,
            "planning_time": planning_time,
            "vertices": plan.vertices,
            "start_configuration": [float(x) for x in plan.q_start],
        },
        "time_law": {
            "torque_margin": task.time_law.torque_margin,
            "velocity_margin": task.time_law.velocity_margin,
            "force_rate": task.time_law.force_rate,
            "notes": list(timed.notes),
        },
        "stops": stops_record(timed),
        "references": references_record(cell, tr),
        "subproblems": subproblems,
        "certificate": certificate.as_dict(),
        "columns": [{"name": c.name, "unit": c.unit, "description": c.description} for c in columns],
        "phases": phases,
        "segments": _runs(tr.segment),
        "rest": _runs(tr.rest.astype(int)),
        "files": files,
    }


def write_manifest(folder: Path, content: dict) -> None:
    (folder / FILE).write_text(json.dumps(content, indent=2, sort_keys=False) + "\n")
