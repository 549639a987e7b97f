"""plots/: the figures a person reads to judge a plan, as PNG files.

- torques.png: each joint's feed-forward torque with its limit and the limit less the time law's reserve;
- velocities.png: each active joint's velocity with its limit, in the task file's units (deg/s, m/s for a prismatic
  joint);
- torque_rates.png: each joint's torque rate (the difference of consecutive exported torques over the period)
  with its limit;
- time_history.png: the path parameter s(t) with the segment junctions, and the path speed ds/dt;
- tool_speed.png: the tool tip's speed |J(q) q-dot| with each segment's speed target (and its 1 % band) or max;
- task_error.png: |k(q) - y_d(s) - p n_in| in µm (p the references' depth in a pressed surface) against the
  certificate's tolerance;
- clearance.png: per obstacle, the distance of the robot's bodies to it over time against the clearance it needs;
- tool_path.png: the tool tip's path seen from above, from the side and from the front, with the obstacles;
- force.png: the desired contact force, only for a task with contact.

Every time plot shades the phases at rest (grey) and in contact (blue, per surface) and names them in its legend.
Drawn with matplotlib's Agg backend and no metadata that changes between runs: the same plan gives the same bytes.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tcmpc.model.workcell import Workcell
from tcmpc.trajectory import Trajectory

FOLDER = "plots"
_METADATA = {"Software": None}
_DPI = 90
#: zlib level of the PNG files: 1 encodes them about 1.5x faster than the default 6, the files about 20 % larger.
_PNG_LEVEL = 1
#: Largest number of samples at which the clearance plot computes distances (evenly spread, ends included).
CLEARANCE_SAMPLES = 400
#: Samples of the separation plot (each costs a distance query per robot body and person's part).
SEPARATION_SAMPLES = 400
_REST = {"facecolor": "none", "edgecolor": "0.65", "hatch": "//", "lw": 0}
_CONTACT_COLORS = ("tab:blue", "tab:purple", "tab:cyan", "tab:olive")
_LIMIT = {"color": "tab:red", "lw": 0.9, "ls": "--"}


@dataclass(frozen=True)
class Span:
    """A time interval [s] of the trajectory with a label (a rest, or a contact with a surface)."""

    start: float
    end: float
    label: str


def _runs(labels: list[str | None], t: np.ndarray) -> list[Span]:
    spans, first = [], 0
    for k in range(1, len(labels) + 1):
        if k == len(labels) or labels[k] != labels[first]:
            label = labels[first]
            if label is not None and k - 1 > first:
                spans.append(Span(float(t[first]), float(t[k - 1]), label))
            first = k
    return spans


def rest_spans(trajectory: Trajectory) -> list[Span]:
    """The intervals where the robot stands still by design (longer than one sample)."""
    return _runs(["at rest" if r else None for r in trajectory.rest], trajectory.t)


def contact_spans(trajectory: Trajectory, cell: Workcell) -> list[Span]:
    """The intervals where the tool tip is on a contact surface, labelled with the surface's name: on a contact
    segment, and at rest next to one while a force is built up or released there."""
    path = cell.task.task.path
    pressing = np.linalg.norm(trajectory.force, axis=1) > 0
    labels: list[str | None] = []
    for k, press in zip(trajectory.segment.tolist(), pressing.tolist()):
        label = path[k].contact if k >= 0 else None
        if label is None and press:
            near = [path[j].contact for j in (k - 1, k + 1) if 0 <= j < len(path) and path[j].contact is not None]
            label = near[0] if near else None
        labels.append(label)
    return _runs(labels, trajectory.t)


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


class _Figure:
    """A figure of stacked time plots sharing the t axis, with one legend above them for what every plot shows."""

    def __init__(self, rows: int, title: str, *, height: float = 1.5, cols: int = 1, width: float = 8.5) -> None:
        self.plt = _pyplot()
        self.fig, axes = self.plt.subplots(
            rows, cols, figsize=(width, height * rows + 1.3), sharex=cols == 1, squeeze=False
        )
        self.axes = axes.ravel()
        self.fig.suptitle(title, fontsize=11)
        self.handles: dict[str, object] = {}

    def shade(self, ax, rests: list[Span], contacts: list[Span]) -> None:
        """Grey bands where the robot is at rest, coloured bands where it is in contact."""
        surfaces = sorted({c.label for c in contacts})
        for span in rests:
            ax.axvspan(span.start, span.end, **_REST)
        for span in contacts:
            color = _CONTACT_COLORS[surfaces.index(span.label) % len(_CONTACT_COLORS)]
            ax.axvspan(span.start, span.end, color=color, alpha=0.13, lw=0)
        patches = self.plt.matplotlib.patches
        if rests:
            self.handles.setdefault("at rest", patches.Patch(**_REST))
        for k, name in enumerate(surfaces):
            color = _CONTACT_COLORS[k % len(_CONTACT_COLORS)]
            self.handles.setdefault(f"in contact with {name}", patches.Patch(color=color, alpha=0.13, lw=0))

    def name(self, label: str, artist) -> None:
        """Add an artist to the legend (once per label)."""
        self.handles.setdefault(label, artist)

    def save(self, path: Path, *, xlabel: str | None = "t [s]", titled: bool = False) -> None:
        if xlabel:
            self.axes[-1].set_xlabel(xlabel)
            # Fewer ticks: drawing them is most of a figure's time, and 6 are as readable.
            self.axes[-1].xaxis.set_major_locator(self.plt.MaxNLocator(nbins=6))
            for ax in self.axes:
                if ax.get_yscale() == "linear":
                    ax.yaxis.set_major_locator(self.plt.MaxNLocator(nbins=4))
        top = 1.0 - 0.55 / self.fig.get_figheight()
        legend_rows = 0
        if self.handles:
            longest = max(len(label) for label in self.handles)
            ncol = max(1, min(len(self.handles), int(self.fig.get_figwidth() * 11 // (longest + 6))))
            legend_rows = -(-len(self.handles) // ncol)
            self.fig.legend(
                list(self.handles.values()),
                list(self.handles.keys()),
                loc="upper center",
                bbox_to_anchor=(0.5, top),
                ncol=ncol,
                fontsize=8.5,
                frameon=False,
            )
        top -= (0.22 * legend_rows + 0.05 + (0.3 if titled else 0.0)) / self.fig.get_figheight()
        bottom = 0.5 / self.fig.get_figheight()
        left = 0.11 if xlabel else 0.06
        self.fig.subplots_adjust(left=left, right=0.98, top=top, bottom=bottom, hspace=0.18, wspace=0.28)
        self.fig.savefig(path, dpi=_DPI, metadata=_METADATA, pil_kwargs={"compress_level": _PNG_LEVEL})
        self.plt.close(self.fig)


def _segment_limits(cell: Workcell, trajectory: Trajectory, base: np.ndarray, kind: str) -> np.ndarray:
    """Per sample and joint, the limit in force (the model's, scaled where a segment sets `limits`), shape (n, nj)."""
    limits = np.tile(base, (len(trajectory), 1))
    for k, segment in enumerate(cell.task.task.path):
        if segment.limits is not None:
            limits[trajectory.segment == k] *= getattr(segment.limits, f"{kind}_scale")
    return limits


def _joint_label(cell: Workcell, j: int, unit: str) -> str:
    name = cell.robot.joint_names[j]
    frozen = "\n(frozen)" if j not in set(cell.robot.active_index.tolist()) else ""
    return f"{name} [{unit}]{frozen}"


def _plot_joints(cell: Workcell, tr: Trajectory, path: Path, kind: str) -> None:
    """Torques of every joint (a frozen one holds its torque); velocities of the active joints (a frozen one's is 0)."""
    robot = cell.robot
    revolute = robot.revolute
    if kind == "torques":
        what, values, base = "torque", tr.tau, robot.full_limits.torque
        units = np.where(revolute, "Nm", "N")
        scale = np.ones(len(revolute))
        shown = list(range(len(robot.joint_names)))
    else:
        what, values, base = "velocity", tr.qd, robot.full_limits.velocity
        units = np.where(revolute, "deg/s", "m/s")
        scale = np.where(revolute, 180.0 / np.pi, 1.0)
        shown = robot.active_index.tolist()
    limits = _segment_limits(cell, tr, base, what) * scale
    frozen = [robot.joint_names[j] for j in range(len(robot.joint_names)) if j not in shown]
    note = f" ({', '.join(frozen)} frozen: 0)" if frozen else ""
    fig = _Figure(len(shown), f"{cell.task.title}: joint {kind} and their limits{note}")
    rests, contacts = rest_spans(tr), contact_spans(tr, cell)
    for j, ax in zip(shown, fig.axes):
        fig.shade(ax, rests, contacts)
        (line,) = ax.plot(tr.t, values[:, j] * scale[j], lw=1.1, color="tab:blue")
        fig.name(f"joint {what}", line)
        for sign in (1, -1):
            (limit,) = ax.plot(tr.t, sign * limits[:, j], **_LIMIT)
        fig.name(f"{what} limit (the model's, scaled where a segment sets limits)", limit)
        ax.set_ylabel(_joint_label(cell, j, str(units[j])), fontsize=8.5)
        ax.tick_params(labelsize=8)
        ax.margins(x=0)
    fig.save(path)


def _plot_torque_rates(cell: Workcell, tr: Trajectory, path: Path) -> None:
    """Every joint's torque rate between consecutive samples [Nm/s] against its limit (scaled on the segment)."""
    robot = cell.robot
    dt = np.diff(tr.t)
    rates = np.diff(tr.tau, axis=0) / dt[:, None]
    t_mid = 0.5 * (tr.t[1:] + tr.t[:-1])
    _, _, limit = cell.limits.rates_along(np.clip(tr.segment, 0, None))
    limit = np.minimum(limit[1:], limit[:-1])
    fig = _Figure(len(robot.joint_names), f"{cell.task.title}: joint torque rates and their limits", height=1.3)
    rests, contacts = rest_spans(tr), contact_spans(tr, cell)
    for j, ax in enumerate(fig.axes):
        fig.shade(ax, rests, contacts)
        (line,) = ax.plot(t_mid, rates[:, j], lw=1.0, color="tab:blue")
        fig.name("torque rate (tau_[k+1] - tau_[k]) / period", line)
        if np.isfinite(limit[:, j]).all():
            for sign in (1, -1):
                (bound,) = ax.plot(t_mid, sign * limit[:, j], **_LIMIT)
            fig.name("torque-rate limit (scaled where a segment sets limits)", bound)
        ax.set_ylabel(_joint_label(cell, j, "Nm/s"), fontsize=8.5)
        ax.tick_params(labelsize=8)
        ax.margins(x=0)
    fig.save(path)


def _plot_tool_speed(cell: Workcell, tr: Trajectory, path: Path) -> None:
    """The tool tip's speed [m/s] with each segment's target (and the band it is held in) or max, drawn over the
    samples on that segment."""
    from tcmpc.timelaw.speed import HOLD_BAND, tip_speeds

    speed = tip_speeds(cell.robot, tr.q, tr.qd)
    fig = _Figure(1, f"{cell.task.title}: tool tip speed", height=2.8)
    ax = fig.axes[0]
    fig.shade(ax, rest_spans(tr), contact_spans(tr, cell))
    (line,) = ax.plot(tr.t, speed, lw=1.1, color="tab:blue")
    fig.name("|J(q) q-dot|, tool tip speed from the joints", line)
    for k, segment in enumerate(cell.task.task.path):
        rows = np.flatnonzero(tr.segment == k)
        if segment.speed is None or len(rows) < 2:
            continue
        t = tr.t[rows[[0, -1]]]
        if segment.speed.target is not None:
            target = segment.speed.target
            (mark,) = ax.plot(t, [target, target], color="tab:green", lw=1.0, ls="--")
            fig.name("speed target of the segment", mark)
            band = ax.fill_between(t, target * (1 - HOLD_BAND), target * (1 + HOLD_BAND), color="tab:green", alpha=0.25)
            fig.name(f"within {100 * HOLD_BAND:g} % of the target", band)
        elif segment.speed.max is not None:
            (mark,) = ax.plot(t, [segment.speed.max] * 2, **_LIMIT)
            fig.name("speed max of the segment", mark)
    ax.set_ylabel("tool speed [m/s]")
    ax.set_ylim(bottom=0)
    ax.margins(x=0)
    fig.save(path)


def _plot_time_history(cell: Workcell, tr: Trajectory, path: Path) -> None:
    fig = _Figure(2, f"{cell.task.title}: time history of the path parameter", height=2.0)
    rests, contacts = rest_spans(tr), contact_spans(tr, cell)
    speed = np.gradient(tr.s, tr.t)
    for ax, values, label in ((fig.axes[0], tr.s, "s [m]"), (fig.axes[1], speed, "ds/dt [m/s]")):
        fig.shade(ax, rests, contacts)
        (line,) = ax.plot(tr.t, values, lw=1.2, color="tab:blue")
        ax.set_ylabel(label)
        ax.margins(x=0)
    fig.name("s(t), arc length along the path", line)
    for s in cell.path.junctions:
        junction = fig.axes[0].axhline(s, color="0.45", lw=0.7, ls=":")
        fig.name("junction of two path segments", junction)
    fig.save(path)


def _plot_task_error(cell: Workcell, tr: Trajectory, path: Path) -> None:
    from tcmpc.compliance import offsets
    from tcmpc.verify.certificate import TASK_ERROR_TOLERANCE

    # The references sit inside a pressed surface as deep as it returns f_d: the error is against that.
    reference = tr.tip_d + offsets(cell, tr)
    error = np.where(tr.segment >= 0, np.linalg.norm(tr.tip - reference, axis=1), np.nan) * 1e6
    fig = _Figure(1, f"{cell.task.title}: task error", height=2.6)
    ax = fig.axes[0]
    fig.shade(ax, rest_spans(tr), contact_spans(tr, cell))
    (line,) = ax.plot(tr.t, error, lw=1.0, color="tab:blue")
    fig.name("|k(q) - y_d(s) - p n_in|, tool tip from the joints vs the path (p: depth in a pressed surface)", line)
    tolerance = ax.axhline(TASK_ERROR_TOLERANCE * 1e6, **_LIMIT)
    fig.name(f"certificate's tolerance ({TASK_ERROR_TOLERANCE * 1e6:g} µm)", tolerance)
    ax.set_yscale("log")
    ax.set_ylim(top=TASK_ERROR_TOLERANCE * 1e6 * 5)
    ax.set_ylabel("task error [µm]")
    ax.margins(x=0)
    fig.save(path)


def _plot_force(cell: Workcell, tr: Trajectory, path: Path) -> None:
    fig = _Figure(1, f"{cell.task.title}: desired contact force", height=2.6)
    ax = fig.axes[0]
    fig.shade(ax, rest_spans(tr), contact_spans(tr, cell))
    (line,) = ax.plot(tr.t, np.linalg.norm(tr.force, axis=1), lw=1.2, color="tab:blue")
    fig.name("|f_d|, pressed along the surface's inward normal", line)
    ax.set_ylabel("|f_d| [N]")
    ax.set_ylim(bottom=0)
    ax.margins(x=0)
    fig.save(path)


def _plot_clearance(cell: Workcell, tr: Trajectory, path: Path) -> None:
    from .clearance import clearances

    found = clearances(cell, tr, CLEARANCE_SAMPLES)
    fig = _Figure(len(found), f"{cell.task.title}: distance of the robot to each obstacle", height=1.7)
    rests, contacts = rest_spans(tr), contact_spans(tr, cell)
    for ax, item in zip(fig.axes, found):
        fig.shade(ax, rests, contacts)
        if np.isfinite(item.arm).any():
            (arm,) = ax.plot(item.t, item.arm * 1e3, lw=1.1, color="tab:blue")
            fig.name("arm links (closest)", arm)
        if item.tool is not None:
            (tool,) = ax.plot(item.t, item.tool * 1e3, lw=1.1, color="tab:green")
            fig.name("tool (signed: below 0 where it goes in)", tool)
        (required,) = ax.plot(item.t, np.full(len(item.t), item.required * 1e3), **_LIMIT)
        fig.name(f"required clearance ({item.required * 1e3:g} mm)", required)
        if item.tool_required is not None and (item.tool_required != item.required).any():
            (touch,) = ax.plot(item.t, item.tool_required * 1e3, color="tab:green", lw=0.9, ls="--")
            fig.name("required of the tool (a small depth where its tip may touch)", touch)
        ax.set_ylabel(f"{item.name}\n[mm]", fontsize=8.5)
        ax.set_ylim(bottom=-0.05 * ax.get_ylim()[1])  # a requirement of 0 stays visible
        ax.tick_params(labelsize=8)
        ax.margins(x=0)
    fig.save(path)


def _plot_separation(cell: Workcell, tr: Trajectory, path: Path) -> None:
    from .separation import separations

    found = separations(cell, tr, SEPARATION_SAMPLES)
    fig = _Figure(len(found), f"{cell.task.title}: separation from each person and S_p (ISO/TS 15066)", height=1.9)
    rests, contacts = rest_spans(tr), contact_spans(tr, cell)
    for ax, item in zip(fig.axes, found):
        fig.shade(ax, rests, contacts)
        (distance,) = ax.plot(item.t, item.distance, lw=1.1, color="tab:blue")
        fig.name("separation (closest robot body)", distance)
        (needed,) = ax.plot(item.t, item.protective, lw=1.1, color="tab:orange")
        fig.name("S_p of the body with the least margin", needed)
        (rest,) = ax.plot(item.t, np.full(len(item.t), item.at_rest), **_LIMIT)
        fig.name("S_p at rest", rest)
        k = int(np.argmin(item.margin))
        ax.plot(item.t[k], item.distance[k], "v", color="tab:red", ms=5)
        ax.set_ylabel(f"{item.name}\n[m]", fontsize=8.5)
        ax.text(
            0.99,
            0.92,
            f"least margin {item.margin[k] * 1e3:.0f} mm at t = {item.t[k]:.2f} s",
            fontsize=7.5,
            ha="right",
            va="top",
            transform=ax.transAxes,
        )
        ax.tick_params(labelsize=8)
        ax.margins(x=0)
    fig.save(path)


def _fibonacci_sphere(n: int) -> np.ndarray:
    k = np.arange(n) + 0.5
    z = 1 - 2 * k / n
    phi = np.pi * (1 + 5**0.5) * k
    r = np.sqrt(1 - z * z)
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


def shape_points(shape) -> np.ndarray:
    """Points on the boundary of a primitive solid in its own frame whose convex hull is the solid, shape (n, 3)."""
    if shape.kind == "box":
        corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
        return corners * np.asarray(shape.half_extents)
    ball = _fibonacci_sphere(300) * shape.radius
    if shape.kind == "sphere":
        return ball
    if shape.kind == "capsule":
        return np.vstack([ball + [0, 0, shape.half_length], ball - [0, 0, shape.half_length]])
    angle = np.linspace(0, 2 * np.pi, 97)[:-1]
    ring = np.column_stack([shape.radius * np.cos(angle), shape.radius * np.sin(angle), np.zeros_like(angle)])
    return np.vstack([ring + [0, 0, shape.half_length], ring - [0, 0, shape.half_length]])


def _outline(points: np.ndarray, axes: tuple[int, int]) -> np.ndarray:
    """The convex outline of world points seen along the remaining axis, shape (m, 2)."""
    from scipy.spatial import ConvexHull

    flat = points[:, axes]
    return flat[ConvexHull(flat).vertices]


_OBSTACLE_COLORS = ("tab:brown", "tab:gray", "tab:olive", "tab:purple", "tab:cyan", "tab:pink", "tab:red")


def _view_box(points: np.ndarray, outlines: list[np.ndarray], pad: float, reach: float) -> tuple[np.ndarray, ...]:
    """The view: the tip's path and the robot base with `pad` around, grown to show the obstacles up to `reach` from
    the path (a table or a wall is cut there)."""
    low, high = points.min(axis=0) - pad, points.max(axis=0) + pad
    if outlines:
        every = np.vstack(outlines)
        low = np.minimum(low, np.maximum(every.min(axis=0), points.min(axis=0) - reach))
        high = np.maximum(high, np.minimum(every.max(axis=0), points.max(axis=0) + reach))
    return low, high


@dataclass(frozen=True)
class Outline:
    """An obstacle seen along one world axis at time t [s]: its convex outline, shape (m, 2), and how it is drawn
    (`pose` is "first", "nearest" (the moving obstacle's pose nearest the tool tip), "last" or "static")."""

    name: str
    t: float
    points: np.ndarray
    pose: str
    below: bool


def _nearest_time(obstacle, tr: Trajectory) -> float:
    """The time [s] at which a moving obstacle comes nearest the tool tip."""
    from .clearance import sample_rows

    rows = sample_rows(len(tr), 300)
    gaps = [float(obstacle.signed_distance(tr.tip[k], float(tr.t[k]))[0]) for k in rows]
    return float(tr.t[rows[int(np.argmin(gaps))]])


def _groups(cell: Workcell) -> dict[str, str]:
    """What each obstacle is drawn as: its own name, or its person's for a part of a person's body."""
    groups = {o.name: o.name for o in cell.scene.obstacles}
    groups.update({part.name: person.name for person in cell.scene.people for part in person.parts})
    return groups


def _obstacle_outlines(cell: Workcell, tr: Trajectory, axes: tuple[int, int]) -> list[Outline]:
    """Every obstacle seen along the remaining axis; a moving one at its first pose, nearest the tip, and last
    (a person's parts at the times of the person's first part, so that the body is drawn whole).
    In the top view, an obstacle wholly below the tool tip's path is marked `below` (it is drawn as an outline)."""
    out = []
    lowest = float(tr.tip[:, 2].min())
    groups = _groups(cell)
    people = {p.name for p in cell.scene.people}
    nearest: dict[str, float] = {}
    for obstacle in cell.scene.obstacles:
        local = shape_points(obstacle.shape)
        group = groups[obstacle.name]
        if obstacle.moving:
            if group not in nearest:
                nearest[group] = _nearest_time(obstacle, tr)
            times = [(float(tr.t[0]), "first"), (nearest[group], "nearest"), (float(tr.t[-1]), "last")]
        else:
            times = [(float(tr.t[0]), "static")]
        for t, pose in times:
            M = obstacle.placement(t)
            world = local @ M.rotation.T + M.translation
            # A person is drawn whole, legs too.
            below = axes == (0, 1) and float(world[:, 2].max()) < lowest and group not in people
            out.append(Outline(group, t, _outline(world, axes), pose, below))
    return out


def _draw_obstacles(fig: _Figure, ax, cell: Workcell, tr: Trajectory, outlines: list[Outline], axes) -> None:
    """Each obstacle's outline in its own colour, named in the legend; a moving one filled at its first pose and
    where it comes nearest the tip, dashed at its last, with the track of its centre dotted."""
    patches = fig.plt.matplotlib.patches
    groups = _groups(cell)
    names = list(dict.fromkeys(groups.values()))
    for item in outlines:
        color = _OBSTACLE_COLORS[names.index(item.name) % len(_OBSTACLE_COLORS)]
        if item.below:
            continue  # under everything in the top view; the side view shows it
        style: dict[str, object]
        if item.pose == "last":
            style = {"facecolor": "none", "ls": "--"}
        else:
            style = {"facecolor": color, "alpha": 0.3 if item.pose != "nearest" else 0.55}
        patch = ax.add_patch(patches.Polygon(item.points, closed=True, edgecolor=color, lw=1.0, **style))
        kind = "person" if item.name in {p.name for p in cell.scene.people} else "obstacle"
        label = {
            "static": f"{kind} {item.name}",
            "first": f"{item.name} at t = {item.t:.2f} s (start)",
            "nearest": f"{item.name} at t = {item.t:.2f} s (nearest the tip)",
            "last": f"{item.name} at t = {item.t:.2f} s (end)",
        }[item.pose]
        fig.name(label, patch)
    tracked: set[str] = set()
    for obstacle in cell.scene.obstacles:
        group = groups[obstacle.name]
        if obstacle.moving and group not in tracked:
            tracked.add(group)
            color = _OBSTACLE_COLORS[names.index(group) % len(_OBSTACLE_COLORS)]
            track = np.array([obstacle.placement(t).translation for t in np.linspace(tr.t[0], tr.t[-1], 100)])
            (line,) = ax.plot(track[:, axes[0]], track[:, axes[1]], color=color, lw=0.9, ls=":")
            fig.name(f"{group}'s {'track' if group != obstacle.name else 'centre'}, moving", line)


def _plot_tool_path(cell: Workcell, tr: Trajectory, path: Path) -> None:
    fig = _Figure(1, f"{cell.task.title}: the tool tip's path and the obstacles", height=4.0, cols=3, width=13)
    path_points = cell.path(np.linspace(0, cell.path.length, 400))
    contact = np.array([cell.task.task.path[k].contact is not None if k >= 0 else False for k in tr.segment])
    base = np.asarray(cell.task.robot.base.xyz, dtype=float)
    views = (((0, 1), "top view"), ((0, 2), "side view"), ((1, 2), "front view"))
    for ax, (axes, view) in zip(fig.axes, views):
        plane = list(axes)
        outlines = _obstacle_outlines(cell, tr, axes)
        seen = np.vstack([tr.tip[:, plane], path_points[:, plane], base[plane]])
        low, high = _view_box(seen, [o.points for o in outlines], 0.1, 0.35)
        _draw_obstacles(fig, ax, cell, tr, outlines, axes)
        (desired,) = ax.plot(path_points[:, axes[0]], path_points[:, axes[1]], color="0.55", lw=3.0)
        fig.name("path y_d(s)", desired)
        (tip,) = ax.plot(tr.tip[:, axes[0]], tr.tip[:, axes[1]], color="tab:blue", lw=1.0)
        fig.name("tool tip k(q(t))", tip)
        if contact.any():
            pressed = np.where(contact[:, None], tr.tip, np.nan)
            (on,) = ax.plot(pressed[:, axes[0]], pressed[:, axes[1]], color="tab:orange", lw=1.6)
            fig.name("tool tip in contact", on)
        (start,) = ax.plot(*tr.tip[0, plane], "o", color="tab:green", ms=5)
        fig.name("start", start)
        (end,) = ax.plot(*tr.tip[-1, plane], "s", color="tab:red", ms=5, mfc="none")
        fig.name("end", end)
        (robot,) = ax.plot(*base[plane], "^", color="k", ms=6)
        fig.name("robot base", robot)
        ax.set_xlim(low[0], high[0])
        ax.set_ylim(low[1], high[1])
        ax.set_aspect("equal", adjustable="box")
        names = "xyz"
        ax.set_xlabel(f"{names[axes[0]]} [m]")
        ax.set_ylabel(f"{names[axes[1]]} [m]")
        hidden = sorted({o.name for o in outlines if o.below})
        note = f"; {', '.join(hidden)} below it, not drawn" if hidden else ""
        # A text above the axes rather than a title: placing a title measures every tick label first.
        ax.text(
            0.5,
            1.02,
            f"{view} (world {names[axes[0]]}-{names[axes[1]]}{note})",
            fontsize=9.5,
            ha="center",
            va="bottom",
            transform=ax.transAxes,
        )
        ax.tick_params(labelsize=8)
    fig.save(path, xlabel=None, titled=True)


def write_plots(trajectory: Trajectory, folder: Path, cell: Workcell) -> list[str]:
    """Write the figures into folder/plots; returns the file names written (relative to `folder`)."""
    out = folder / FOLDER
    out.mkdir(exist_ok=True)
    tr = trajectory
    plots = [
        ("torques", lambda p: _plot_joints(cell, tr, p, "torques")),
        ("velocities", lambda p: _plot_joints(cell, tr, p, "velocities")),
        ("torque_rates", lambda p: _plot_torque_rates(cell, tr, p)),
        ("time_history", lambda p: _plot_time_history(cell, tr, p)),
        ("tool_speed", lambda p: _plot_tool_speed(cell, tr, p)),
        ("task_error", lambda p: _plot_task_error(cell, tr, p)),
    ]
    if any(o.clearance is None for o in cell.scene.obstacles):
        plots.append(("clearance", lambda p: _plot_clearance(cell, tr, p)))
    if cell.scene.people:
        plots.append(("separation", lambda p: _plot_separation(cell, tr, p)))
    plots.append(("tool_path", lambda p: _plot_tool_path(cell, tr, p)))
    if any(segment.contact is not None for segment in cell.task.task.path):
        plots.append(("force", lambda p: _plot_force(cell, tr, p)))
    written = []
    for name, draw in plots:
        draw(out / f"{name}.png")
        written.append(f"{FOLDER}/{name}.png")
    return written
