"""`tcmpc lint --explain`: what the compiler understood of a task: segments, transition points, subproblems."""

from __future__ import annotations

import numpy as np

from tcmpc.model.forces import ForceProfile
from tcmpc.model.split import split

from .context import LintContext


def explain(context: LintContext) -> str:
    """A plain-text account of the task's path, transitions and subproblems (empty if the path is invalid)."""
    task, path, junctions = context.task, context.path, context.junctions
    if path is None or junctions is None:
        return ""
    forces: ForceProfile = context.forces
    out = [f"task {task.title}: path of {len(path.segments)} segment(s), {path.length:.4f} m"]
    out.append("segments:")
    for i, (segment, geometry) in enumerate(zip(task.task.path, path.segments)):
        a, b = path.offsets[i], path.offsets[i + 1]
        s = np.linspace(a, b, 201)
        peak = float(forces.magnitude(s, np.full(s.shape, i)).max())
        contact = f"contact {segment.contact}" if segment.contact else "free"
        force = f", force up to {peak:g} N" if peak > 0 else ""
        stop = ", stop at end" if segment.stop else ""
        out.append(
            f"  {i + 1}. {segment.kind:<6} s {a:.4f} .. {b:.4f} m ({geometry.length:.4f} m), {contact}{force}{stop}"
        )
    out.append("transition points:")
    transitions = [j for j in junctions if j.transition]
    if not transitions:
        out.append("  none")
    for j in transitions:
        kind = "smooth" if j.smooth else "nonsmooth"
        crossing = "at rest (stop)" if j.stop else "at speed"
        surfaces = " -> ".join(c or "free" for c in (j.contact_in, j.contact_out))
        out.append(
            f"  s = {j.s:.4f} m after segment {j.index + 1}: {kind}, {j.transition} contact ({surfaces}), "
            f"crossed {crossing}, force {j.transition_force:g} N, tangent offset {j.tangent_offset:.2g}"
        )
    corners = [j for j in junctions if j.corner and not j.transition]
    for j in corners:
        out.append(
            f"  s = {j.s:.4f} m after segment {j.index + 1}: corner of {np.degrees(j.corner_angle):.3g} deg"
            f"{' (stop)' if j.stop else ''}"
        )
    out.append("subproblems (each starts and ends at rest):")
    for sp in split(task, path):
        out.append(f"  {sp.index + 1}. segments {sp.first + 1}..{sp.last + 1}, s {sp.s_start:.4f} .. {sp.s_end:.4f} m")
    return "\n".join(out)
