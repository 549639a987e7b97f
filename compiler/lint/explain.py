"""`tcmpc lint --explain`: what the compiler understood of a task: segments, transition points, subproblems,
and the people in the cell.

`explanation` gives it as data (for `--format json`), `explain` as text. A task with lint errors is explained as
far as it could be built: without a path, only why; without a usable scene, the segments and subproblems only.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from tcmpc.model.scene import Person
from tcmpc.model.split import split

from .context import LintContext


def explanation(context: LintContext) -> dict[str, Any]:
    """What the compiler understood of the task: lengths in m, forces in N, angles in deg.

    `segments`, `transitions`, `corners` and `subproblems` are None where they could not be worked out, and
    `not_explained` says why.
    """
    task, path = context.task, context.path
    out: dict[str, Any] = {
        "task": task.title,
        "length": None,
        "segments": None,
        "transitions": None,
        "corners": None,
        "subproblems": None,
        "not_explained": [],
    }
    if path is None:
        reason = context.path_error or "the path has errors"
        out["not_explained"].append(f"the path could not be built: {reason}")
        return out
    out["length"] = path.length
    forces = context.forces
    segments = []
    for i, (segment, geometry) in enumerate(zip(task.task.path, path.segments)):
        a, b = float(path.offsets[i]), float(path.offsets[i + 1])
        peak = None
        if forces is not None:
            s = np.linspace(a, b, 201)
            peak = float(forces.magnitude(s, np.full(s.shape, i)).max())
        segments.append(
            {
                "index": i + 1,
                "kind": segment.kind,
                "s_start": a,
                "s_end": b,
                "length": float(geometry.length),
                "contact": segment.contact,
                "force_max": peak,
                "stop": bool(segment.stop),
                "speed_max": None if segment.speed is None else segment.speed.max,
                "speed_target": None if segment.speed is None else segment.speed.target,
                "max_tilt": segment.tool_axis.max_tilt if segment.tool_axis is not None else None,
                "tool_direction": _tool_direction(segment),
            }
        )
    out["segments"] = segments
    out["subproblems"] = [
        {
            "index": sp.index + 1,
            "segments": [sp.first + 1, sp.last + 1],
            "s_start": float(sp.s_start),
            "s_end": float(sp.s_end),
        }
        for sp in split(task, path)
    ]
    if task.scene.humans and context.scene is not None:
        out["people"] = [_person(person) for person in context.scene.people]
    junctions = context.junctions
    if junctions is None:
        out["not_explained"].append("the transition points need a valid scene (see the scene's errors)")
        return out
    out["transitions"] = [
        {
            "s": float(j.s),
            "after_segment": j.index + 1,
            "smooth": bool(j.smooth),
            "kind": j.transition,
            "contact_in": j.contact_in,
            "contact_out": j.contact_out,
            "stop": bool(j.stop),
            "force": float(j.transition_force),
            "tangent_offset": float(j.tangent_offset),
        }
        for j in junctions
        if j.transition
    ]
    out["corners"] = [
        {
            "s": float(j.s),
            "after_segment": j.index + 1,
            "angle": float(np.degrees(j.corner_angle)),
            "stop": bool(j.stop),
        }
        for j in junctions
        if j.corner and not j.transition
    ]
    return out


def _person(person: Person) -> dict[str, Any]:
    """A person as the planner and the time law see it: S_p at rest [m], the stopping time [s], when it moves."""
    times = [t for part in person.parts for t in part.waypoint_times]
    return {
        "name": person.name,
        "parts": len(person.parts),
        "rest_distance": person.rest_distance,
        "stopping_time": person.stopping_time,
        "speed_lever": person.speed_lever,
        "moving": [min(times), max(times)] if times else None,
    }


def _tool_direction(segment: Any) -> list[float] | str | None:
    """The direction a segment's tool-axis bound holds the tool to: its own, "inward normal" on a contact, or None."""
    axis = segment.tool_axis
    if axis is None:
        return None
    if axis.direction is not None:
        return [float(x) for x in axis.direction]
    return "inward normal" if segment.contact is not None else None


def explain(context: LintContext) -> str:
    """A plain-text account of the task's path, transitions and subproblems, as far as they could be built."""
    return render(explanation(context))


def render(facts: dict[str, Any]) -> str:
    """The text of an `explanation`."""
    if facts["segments"] is None:
        return "\n".join(f"task {facts['task']}: {reason}" for reason in facts["not_explained"])
    out = [f"task {facts['task']}: path of {len(facts['segments'])} segment(s), {facts['length']:.4f} m"]
    out.append("segments:")
    for seg in facts["segments"]:
        contact = f"contact {seg['contact']}" if seg["contact"] else "free"
        force = f", force up to {seg['force_max']:g} N" if seg["force_max"] else ""
        stop = ", stop at end" if seg["stop"] else ""
        speed = f", speed target {seg['speed_target']:g} m/s" if seg.get("speed_target") is not None else ""
        speed += f", speed max {seg['speed_max']:g} m/s" if seg.get("speed_max") is not None else ""
        axis = ""
        if seg["max_tilt"] is not None:
            towards = seg["tool_direction"]
            if isinstance(towards, list):
                towards = "[" + ", ".join(f"{x:g}" for x in towards) + "]"
            else:
                towards = "the inward normal" if towards else "no direction (TC331)"
            axis = f", tool axis within {seg['max_tilt']:g} deg of {towards}"
        out.append(
            f"  {seg['index']}. {seg['kind']:<6} s {seg['s_start']:.4f} .. {seg['s_end']:.4f} m "
            f"({seg['length']:.4f} m), {contact}{force}{speed}{axis}{stop}"
        )
    out.append("transition points:")
    if facts["transitions"] is None:
        out.append("  not worked out: " + "; ".join(facts["not_explained"]))
    elif not facts["transitions"]:
        out.append("  none")
    for j in facts["transitions"] or ():
        kind = "smooth" if j["smooth"] else "nonsmooth"
        crossing = "at rest (stop)" if j["stop"] else "at speed"
        surfaces = " -> ".join(c or "free" for c in (j["contact_in"], j["contact_out"]))
        out.append(
            f"  s = {j['s']:.4f} m after segment {j['after_segment']}: {kind}, {j['kind']} contact ({surfaces}), "
            f"crossed {crossing}, force {j['force']:g} N, tangent offset {j['tangent_offset']:.2g}"
        )
    for j in facts["corners"] or ():
        out.append(
            f"  s = {j['s']:.4f} m after segment {j['after_segment']}: corner of {j['angle']:.3g} deg"
            f"{' (stop)' if j['stop'] else ''}"
        )
    out.append("subproblems (each starts and ends at rest):")
    for sp in facts["subproblems"]:
        first, last = sp["segments"]
        out.append(f"  {sp['index']}. segments {first}..{last}, s {sp['s_start']:.4f} .. {sp['s_end']:.4f} m")
    if facts.get("people"):
        out.append("people (S_p = S_p at rest + (T_r + T_s / 2) times the robot's speed towards them):")
    for p in facts.get("people") or ():
        moving = "static" if p["moving"] is None else f"moving from t = {p['moving'][0]:g} to {p['moving'][1]:g} s"
        out.append(
            f"  {p['name']}: {p['parts']} capsules, {moving}, S_p at rest {p['rest_distance']:.3f} m, "
            f"T_s {p['stopping_time']:.3f} s, T_r + T_s / 2 = {p['speed_lever']:.3f} s"
        )
    return "\n".join(out)
