"""The desired tool-tip path y_d(s), parametrized by arc length, with exact first and second derivatives.

Each segment is evaluated at distances d in [0, length] from its start; `Path` chains them so that s runs from 0 to
the total length. Derivatives are with respect to arc length: |y_d'| = 1 and y_d'' is the curvature vector.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from tcmpc.constants import (
    ARC_COLLINEAR_SINE,
    ARC_RADIUS_TOLERANCE,
    MAX_PATH_CHECK_POINTS,
    MIN_DIRECTION_NORM,
    MIN_SEGMENT_LENGTH,
)
from tcmpc.errors import PathGeometryError
from tcmpc.task import model as tm

from .geometry import unit

_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(16)
#: Position, first and second derivative with respect to arc length, each of shape (n, 3).
Triple = tuple[np.ndarray, np.ndarray, np.ndarray]


class PathSegment:
    """One segment of the path. Subclasses set `start`, `end`, `length` and implement `evaluate`."""

    start: np.ndarray
    end: np.ndarray
    length: float

    def evaluate(self, d: np.ndarray) -> Triple:
        """Position, first and second derivative with respect to arc length at distances d [m]. Shapes (n, 3)."""
        raise NotImplementedError

    def tangent_at_start(self) -> np.ndarray:
        """y_d' at the segment's start (computed once: junction checks ask for it again and again)."""
        cached: np.ndarray | None = getattr(self, "_tangent_at_start", None)
        if cached is None:
            cached = self.evaluate(np.array([0.0]))[1][0]
            self._tangent_at_start = cached
        return cached.copy()

    def tangent_at_end(self) -> np.ndarray:
        """y_d' at the segment's end (computed once)."""
        cached: np.ndarray | None = getattr(self, "_tangent_at_end", None)
        if cached is None:
            cached = self.evaluate(np.array([self.length]))[1][0]
            self._tangent_at_end = cached
        return cached.copy()


@dataclass
class LinePath(PathSegment):
    start: np.ndarray
    end: np.ndarray
    length: float = field(init=False)

    def __post_init__(self) -> None:
        self.length = float(np.linalg.norm(self.end - self.start))
        self.direction = (self.end - self.start) / self.length if self.length > 0 else np.zeros(3)

    def evaluate(self, d: np.ndarray) -> Triple:
        d = np.asarray(d, dtype=float)[:, None]
        n = d.shape[0]
        return self.start + d * self.direction, np.tile(self.direction, (n, 1)), np.zeros((n, 3))


@dataclass
class ArcPath(PathSegment):
    """A circular arc: y = c + r (cos(d/r) u + sin(d/r) w), with u from the centre to the start, w = n x u."""

    center: np.ndarray
    radius: float
    u: np.ndarray
    w: np.ndarray
    angle: float

    def __post_init__(self) -> None:
        self.length = self.radius * self.angle
        self.start = self.center + self.radius * self.u
        self.end = self.evaluate(np.array([self.length]))[0][0]

    def evaluate(self, d: np.ndarray) -> Triple:
        phi = np.asarray(d, dtype=float)[:, None] / self.radius
        c, s = np.cos(phi), np.sin(phi)
        radial = c * self.u + s * self.w
        return self.center + self.radius * radial, -s * self.u + c * self.w, -radial / self.radius


class SplinePath(PathSegment):
    """A cubic spline through points (chord-length knots), re-parametrized by arc length.

    The arc length of the spline parameter u is integrated by Gauss-Legendre quadrature (16 points on each of four
    pieces per knot interval, exact to ~1e-14 m for these curves) and inverted by Newton's method, so that positions
    and derivatives are those of the arc-length parametrization to round-off.
    """

    PIECES_PER_INTERVAL = 4

    def __init__(self, points: np.ndarray, start_tangent: np.ndarray | None, end_tangent: np.ndarray | None) -> None:
        # Imported here, not with the module: scipy.interpolate takes seconds to import, and only splines need it
        # (lint of a task without one starts that much sooner).
        from scipy.interpolate import CubicSpline

        knots = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
        bc_start = (1, unit(start_tangent)) if start_tangent is not None else (2, np.zeros(3))
        bc_end = (1, unit(end_tangent)) if end_tangent is not None else (2, np.zeros(3))
        self.spline = CubicSpline(knots, points, bc_type=(bc_start, bc_end))
        self.d1 = self.spline.derivative(1)
        self.d2 = self.spline.derivative(2)
        edges = np.linspace(knots[:-1], knots[1:], self.PIECES_PER_INTERVAL + 1, axis=1)[:, :-1].ravel()
        self.u_edges = np.concatenate([edges, [knots[-1]]])
        pieces = self._length_between(self.u_edges[:-1], self.u_edges[1:])
        self.s_edges = np.concatenate([[0.0], np.cumsum(pieces)])
        self.length = float(self.s_edges[-1])
        self.start = points[0].astype(float)
        self.end = points[-1].astype(float)

    def _speed(self, u: np.ndarray) -> np.ndarray:
        speed: np.ndarray = np.linalg.norm(self.d1(u), axis=-1)
        return speed

    def _length_between(self, a: float | np.ndarray, b: float | np.ndarray) -> np.ndarray:
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        mid, half = (a + b) / 2, (b - a) / 2
        u = mid[..., None] + half[..., None] * _GAUSS_X
        length: np.ndarray = half * (self._speed(u) * _GAUSS_W).sum(axis=-1)
        return length

    def parameter(self, d: np.ndarray) -> np.ndarray:
        """The spline parameter u at arc length d."""
        d = np.clip(np.asarray(d, dtype=float), 0.0, self.length)
        piece = np.clip(np.searchsorted(self.s_edges, d, side="right") - 1, 0, len(self.s_edges) - 2)
        u0, s0 = self.u_edges[piece], self.s_edges[piece]
        u1, s1 = self.u_edges[piece + 1], self.s_edges[piece + 1]
        u = u0 + (u1 - u0) * (d - s0) / np.where(s1 > s0, s1 - s0, 1.0)
        for _ in range(8):
            residual = s0 + self._length_between(u0, u) - d
            u = np.clip(u - residual / self._speed(u), u0, u1)
        out: np.ndarray = u
        return out

    def evaluate(self, d: np.ndarray) -> Triple:
        u = self.parameter(d)
        yu, yuu = self.d1(u), self.d2(u)
        speed = np.linalg.norm(yu, axis=-1, keepdims=True)
        t = yu / speed
        normal_part = yuu - (yuu * t).sum(axis=-1, keepdims=True) * t
        return self.spline(u), t, normal_part / speed**2


def _vec(v: tuple[float, ...]) -> np.ndarray:
    return np.asarray(v, dtype=float)


def _arc(index: int, start: np.ndarray, arc: tm.ArcSegment) -> ArcPath:
    center, to = _vec(arc.center), _vec(arc.to)
    a, b = start - center, to - center
    r = float(np.linalg.norm(a))
    if r < MIN_SEGMENT_LENGTH:
        raise PathGeometryError(
            index, "center", "the arc's centre is its start point", "move `center` off the start point"
        )
    if abs(np.linalg.norm(b) - r) > ARC_RADIUS_TOLERANCE:
        raise PathGeometryError(
            index,
            "to",
            f"the arc's end is not on its circle: {np.linalg.norm(b):.6g} m from the centre, the start is "
            f"{r:.6g} m from it",
            "move `to` or `center` so that both ends are at the same distance from the centre",
        )
    cross = np.cross(a, b)
    if arc.normal is None:
        if np.linalg.norm(cross) / (r * r) < ARC_COLLINEAR_SINE:
            if np.dot(a, b) > 0:
                raise PathGeometryError(index, "to", "the arc ends where it starts", "use a `circle` for a full turn")
            raise PathGeometryError(
                index,
                "to",
                "start, centre and end are collinear: the arc's plane is ambiguous",
                "add `normal:` to say which way the half circle turns",
            )
        n = cross / np.linalg.norm(cross)
        angle = math.atan2(float(np.linalg.norm(cross)), float(np.dot(a, b)))
    else:
        n = _vec(arc.normal)
        if np.linalg.norm(n) < MIN_DIRECTION_NORM:
            raise PathGeometryError(index, "normal", "the arc's normal is zero", code="TC201")
        n = n / np.linalg.norm(n)
        if abs(np.dot(n, a)) > ARC_RADIUS_TOLERANCE or abs(np.dot(n, b)) > ARC_RADIUS_TOLERANCE:
            raise PathGeometryError(
                index,
                "normal",
                "the arc's normal is not perpendicular to its plane",
                "give the axis of the circle through start, centre and end",
            )
        angle = math.atan2(float(np.dot(cross, n)), float(np.dot(a, b))) % (2 * math.pi)
    if r * angle < MIN_SEGMENT_LENGTH:
        raise PathGeometryError(index, "to", "the arc ends where it starts", "use a `circle` for a full turn")
    u = a / r
    return ArcPath(center=center, radius=r, u=u, w=np.cross(n, u), angle=angle)


def _circle(index: int, start: np.ndarray, circle: tm.CircleSegment) -> ArcPath:
    center, n = _vec(circle.center), _vec(circle.normal)
    a = start - center
    r = float(np.linalg.norm(a))
    if r < MIN_SEGMENT_LENGTH:
        raise PathGeometryError(index, "center", "the circle's centre is its start point")
    if np.linalg.norm(n) < MIN_DIRECTION_NORM:
        raise PathGeometryError(index, "normal", "the circle's normal is zero", code="TC201")
    n = n / np.linalg.norm(n)
    if abs(np.dot(n, a)) > ARC_RADIUS_TOLERANCE:
        raise PathGeometryError(
            index,
            "normal",
            "the circle's normal is not perpendicular to the radius at the start",
            "the start point must lie in the plane through `center` normal to `normal`",
        )
    u = a / r
    return ArcPath(center=center, radius=r, u=u, w=np.cross(n, u), angle=2 * math.pi * circle.turns)


def _spline(index: int, start: np.ndarray, spline: tm.SplineSegment, tangent_in: np.ndarray | None) -> SplinePath:
    points = np.vstack([start, np.asarray(spline.through, dtype=float)])
    gaps = np.linalg.norm(np.diff(points, axis=0), axis=1)
    if np.any(gaps < MIN_SEGMENT_LENGTH):
        k = int(np.argmax(gaps < MIN_SEGMENT_LENGTH))
        raise PathGeometryError(
            index, "through", f"point {k + 1} of the spline repeats the point before it", "remove the repeated point"
        )
    end_tangent = None
    if spline.end_tangent is not None:
        end_tangent = _vec(spline.end_tangent)
        if np.linalg.norm(end_tangent) < MIN_DIRECTION_NORM:
            raise PathGeometryError(index, "end_tangent", "the spline's end tangent is zero", code="TC201")
    return SplinePath(points, tangent_in, end_tangent)


def build_segment(index: int, start: np.ndarray, segment: tm.Segment, tangent_in: np.ndarray | None) -> PathSegment:
    """The path segment of task segment `index` (0-based) from `start`.

    Raises:
        PathGeometryError: the segment is degenerate (TC301).
    """
    g = segment.geometry
    if isinstance(g, tm.LineSegment):
        seg: PathSegment = LinePath(start, _vec(g.to))
    elif isinstance(g, tm.ArcSegment):
        seg = _arc(index, start, g)
    elif isinstance(g, tm.CircleSegment):
        seg = _circle(index, start, g)
    else:
        seg = _spline(index, start, g, tangent_in)
    if seg.length < MIN_SEGMENT_LENGTH:
        raise PathGeometryError(
            index, segment.kind, f"the segment has zero length ({seg.length:.3g} m)", "remove it or move its end point"
        )
    return seg


class Path:
    """y_d(s), s in [0, length]: the segments chained end to start."""

    def __init__(self, segments: list[PathSegment]) -> None:
        self.segments = segments
        self.offsets = np.concatenate([[0.0], np.cumsum([seg.length for seg in segments])])
        self.length = float(self.offsets[-1])

    @property
    def junctions(self) -> np.ndarray:
        """s at the junctions between segments (not the ends)."""
        return self.offsets[1:-1]

    def segment_index(self, s: np.ndarray) -> np.ndarray:
        """Index of the segment that holds each s; at a junction, the segment that starts there."""
        idx = np.searchsorted(self.offsets, np.asarray(s, dtype=float), side="right") - 1
        return np.clip(idx, 0, len(self.segments) - 1)

    def __call__(self, s: float | np.ndarray, order: int = 0) -> np.ndarray:
        """y_d (order 0), y_d' (1) or y_d'' (2) at s. Shape (n, 3) for an array s, (3,) for a scalar."""
        return self.evaluate(s)[order]

    def evaluate(self, s: float | np.ndarray) -> Triple:
        """y_d, y_d', y_d'' at s [m]; shapes (n, 3) for an array s, (3,) for a scalar."""
        scalar = np.ndim(s) == 0
        at = np.clip(np.atleast_1d(np.asarray(s, dtype=float)), 0.0, self.length)
        out = [np.empty((at.size, 3)) for _ in range(3)]
        idx = self.segment_index(at)
        # Group the points by segment once (a stable sort keeps their order), not a mask per segment: the work
        # is O(n log n) however many segments the path has.
        order = np.argsort(idx, kind="stable")
        bounds = np.searchsorted(idx[order], np.arange(len(self.segments) + 1))
        for k in np.flatnonzero(bounds[1:] > bounds[:-1]):
            chosen = order[bounds[k] : bounds[k + 1]]
            values = self.segments[k].evaluate(at[chosen] - self.offsets[k])
            for o in range(3):
                out[o][chosen] = values[o]
        if scalar:
            return out[0][0], out[1][0], out[2][0]
        return out[0], out[1], out[2]

    def bounded_step(self, step: float, max_points: int = MAX_PATH_CHECK_POINTS) -> float:
        """`step` [m], or the larger step that spreads `max_points` evenly over a long path."""
        return max(step, self.length / max_points)

    def sample_segment(self, segment: int, step: float, max_points: int = MAX_PATH_CHECK_POINTS) -> np.ndarray:
        """s values along one segment, at most `bounded_step(step, max_points)` apart, both ends included."""
        a, b = float(self.offsets[segment]), float(self.offsets[segment + 1])
        return np.linspace(a, b, max(2, int(math.ceil((b - a) / self.bounded_step(step, max_points))) + 1))

    def sample_points(self, step: float, max_points: int = MAX_PATH_CHECK_POINTS) -> np.ndarray:
        """s values from 0 to the length, at most `bounded_step(step, max_points)` apart, segment ends included:
        at most max_points plus two per segment, however long the path."""
        values = [self.sample_segment(k, step, max_points) for k in range(len(self.segments))]
        return np.unique(np.concatenate(values))


def build_path(task: tm.PathTask) -> Path:
    """The path of a task, from `task.start` through its segments.

    Raises:
        PathGeometryError: a segment is degenerate (TC301).
    """
    start = _vec(task.start)
    segments: list[PathSegment] = []
    tangent: np.ndarray | None = None
    for index, segment in enumerate(task.path):
        seg = build_segment(index, start, segment, tangent)
        segments.append(seg)
        start, tangent = seg.end, seg.tangent_at_end()
    return Path(segments)
