"""Path segments: arc-length parametrization, exact derivatives, continuity at junctions."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tcmpc.errors import PathGeometryError
from tcmpc.model.paths import build_path
from tcmpc.task.model import ArcSegment, CircleSegment, LineSegment, PathTask, Segment, SplineSegment


def make(start, *segments) -> PathTask:
    return PathTask(start=tuple(start), path=tuple(segments))


CASES = {
    "line": make((0.4, -0.2, 0.5), Segment(line=LineSegment(to=(0.7, 0.1, 0.4)))),
    "arc": make((0.45, -0.3, 0.5), Segment(arc=ArcSegment(to=(0.7, -0.05, 0.5), center=(0.45, -0.05, 0.5)))),
    "arc-long-way": make(
        (0.45, -0.3, 0.5), Segment(arc=ArcSegment(to=(0.7, -0.05, 0.5), center=(0.45, -0.05, 0.5), normal=(0, 0, -1)))
    ),
    "half-circle": make(
        (0.5, 0.0, 0.5), Segment(arc=ArcSegment(to=(0.7, 0.0, 0.5), center=(0.6, 0, 0.5), normal=(0, 1, 0)))
    ),
    "circle": make((0.7, 0.1, 0.5), Segment(circle=CircleSegment(center=(0.7, 0.0, 0.5), normal=(1, 0, 0), turns=2))),
    "spline": make(
        (0.4, 0.0, 0.5),
        Segment(line=LineSegment(to=(0.5, 0.0, 0.5))),
        Segment(
            spline=SplineSegment(
                through=((0.6, 0.1, 0.55), (0.65, 0.25, 0.5), (0.5, 0.3, 0.45)), end_tangent=(-1, 0, 0)
            )
        ),
    ),
}


@pytest.mark.parametrize("name", CASES)
def test_derivatives_match_finite_differences(name):
    path = build_path(CASES[name])
    h = 1e-5
    s = np.linspace(h, path.length - h, 97)
    s = s[np.min(np.abs(s[:, None] - path.offsets[None, :]), axis=1) > 2 * h]  # not across a junction
    y, dy, ddy = path.evaluate(s)
    yp, dyp, _ = path.evaluate(s + h)
    ym, dym, _ = path.evaluate(s - h)
    assert np.abs((yp - ym) / (2 * h) - dy).max() < 1e-8
    assert np.abs((dyp - dym) / (2 * h) - ddy).max() < 1e-5
    np.testing.assert_allclose(np.linalg.norm(dy, axis=1), 1.0, atol=1e-12)


@pytest.mark.parametrize("name", CASES)
def test_arc_length_is_exact(name):
    path = build_path(CASES[name])
    s = np.linspace(0, path.length, 200_001)
    polyline = np.linalg.norm(np.diff(path(s), axis=0), axis=1).sum()
    # A chord polygon is shorter than the curve by O(h^2 * curvature^2 * length / 24).
    assert abs(polyline - path.length) < 1e-8 * path.length + 1e-9


def test_arc_lengths_in_closed_form():
    assert build_path(CASES["arc"]).length == pytest.approx(0.25 * math.pi / 2, abs=1e-15)
    assert build_path(CASES["arc-long-way"]).length == pytest.approx(0.25 * 3 * math.pi / 2, abs=1e-15)
    assert build_path(CASES["circle"]).length == pytest.approx(2 * 2 * math.pi * 0.1, abs=1e-15)
    half = build_path(CASES["half-circle"])
    assert half.length == pytest.approx(0.1 * math.pi, abs=1e-15)
    assert half(half.length / 2)[2] == pytest.approx(0.6)  # right-hand rule about +y: from -x towards +z


def test_circle_returns_to_its_start():
    path = build_path(CASES["circle"])
    np.testing.assert_allclose(path(path.length), [0.7, 0.1, 0.5], atol=1e-15)


def test_spline_is_tangent_continuous_and_ends_as_told():
    path = build_path(CASES["spline"])
    j = path.offsets[1]
    np.testing.assert_allclose(path(j - 1e-12, 1), path(j, 1), atol=1e-9)
    np.testing.assert_allclose(path(path.length, 1), [-1, 0, 0], atol=1e-12)
    spline = path.segments[1]
    through = [(0.5, 0.0, 0.5), (0.6, 0.1, 0.55), (0.65, 0.25, 0.5), (0.5, 0.3, 0.45)]
    np.testing.assert_allclose(spline.spline(spline.spline.x), through, atol=1e-15)
    # and the arc-length parametrization finds them: s of each knot maps back to the knot
    for k, point in enumerate(through):
        d = spline.s_edges[k * spline.PIECES_PER_INTERVAL]
        np.testing.assert_allclose(spline.evaluate(np.array([d]))[0][0], point, atol=1e-12)


@pytest.mark.parametrize(
    "segment, field",
    [
        (Segment(line=LineSegment(to=(0.5, 0.0, 0.5))), "line"),
        (Segment(arc=ArcSegment(to=(0.8, 0.0, 0.5), center=(0.6, 0.0, 0.5))), "to"),
        (Segment(arc=ArcSegment(to=(0.7, 0.0, 0.5), center=(0.6, 0.0, 0.5))), "to"),
        (Segment(arc=ArcSegment(to=(0.5, 0.0, 0.5), center=(0.6, 0.0, 0.5))), "to"),
        (Segment(arc=ArcSegment(to=(0.7, 0.0, 0.5), center=(0.6, 0.0, 0.5), normal=(1, 0, 0))), "normal"),
        (Segment(circle=CircleSegment(center=(0.6, 0.0, 0.5), normal=(1, 0, 0))), "normal"),
        (Segment(spline=SplineSegment(through=((0.5, 0.0, 0.5),))), "through"),
    ],
)
def test_degenerate_segments(segment, field):
    with pytest.raises(PathGeometryError) as info:
        build_path(make((0.5, 0.0, 0.5), segment))
    assert info.value.field == field and info.value.code == "TC301"


point = st.tuples(*[st.floats(-0.5, 0.5, allow_nan=False)] * 3)


@st.composite
def random_paths(draw):
    start = np.array(draw(point))
    segments, here = [], start
    for _ in range(draw(st.integers(1, 5))):
        kind = draw(st.sampled_from(["line", "arc", "circle", "spline"]))
        offset = np.array(draw(point))
        if np.linalg.norm(offset) < 0.05:
            offset = offset + 0.1
        if kind == "line":
            to = here + offset
            segments.append(Segment(line=LineSegment(to=tuple(to))))
        elif kind in ("arc", "circle"):
            center = here + offset
            radial = here - center
            normal = np.cross(radial, [0.3, -0.7, 0.2])
            if np.linalg.norm(normal) < 1e-3:
                normal = np.cross(radial, [1.0, 0.0, 0.0])
            if kind == "circle":
                segments.append(Segment(circle=CircleSegment(center=tuple(center), normal=tuple(normal))))
                continue
            angle = draw(st.floats(0.2, 5.0))
            n = normal / np.linalg.norm(normal)
            to = center + radial * math.cos(angle) + np.cross(n, radial) * math.sin(angle)
            segments.append(Segment(arc=ArcSegment(to=tuple(to), center=tuple(center), normal=tuple(n))))
            here = to
            continue
        else:
            to = here + offset
            mid = here + 0.5 * offset + np.array([0.05, -0.05, 0.03])
            segments.append(Segment(spline=SplineSegment(through=(tuple(mid), tuple(to)))))
        here = to
    return make(start, *segments)


@settings(max_examples=60, deadline=None)
@given(random_paths())
def test_random_paths_are_continuous_at_every_junction(task):
    path = build_path(task)
    np.testing.assert_allclose(path(0.0), task.start, atol=1e-12)
    for k, s in enumerate(path.offsets[1:-1]):
        before = path.segments[k].evaluate(np.array([path.segments[k].length]))[0][0]
        after = path(s)
        np.testing.assert_allclose(before, after, atol=1e-9)
        np.testing.assert_allclose(path(s - 1e-9), after, atol=1e-8)
    np.testing.assert_allclose(np.linalg.norm(path(path.sample_points(0.01), 1), axis=1), 1.0, atol=1e-9)


@pytest.mark.parametrize("turns, radius", [(1, 0.1), (100, 500.0)])
def test_sampling_is_bounded_however_long_the_path(turns, radius):
    from tcmpc.constants import MAX_PATH_CHECK_POINTS, PATH_CHECK_STEP

    circle = Segment(circle=CircleSegment(center=(radius, 0.0, 0.5), normal=(0, 0, 1), turns=turns))
    path = build_path(make((0.0, 0.0, 0.5), circle, Segment(line=LineSegment(to=(0.0, 0.1, 0.5)))))
    s = path.sample_points(PATH_CHECK_STEP)
    assert len(s) <= MAX_PATH_CHECK_POINTS + 2 * len(path.segments)
    assert s[0] == 0 and s[-1] == path.length and np.all(np.diff(s) > 0)
    assert np.max(np.diff(s)) <= max(PATH_CHECK_STEP, path.length / MAX_PATH_CHECK_POINTS) + 1e-9
    assert set(path.offsets) <= set(s)


def test_evaluation_groups_points_by_segment_in_any_order():
    path = build_path(CASES["spline"])
    s = np.random.default_rng(0).uniform(0, path.length, 200)
    for k in range(3):
        together = path.evaluate(s)[k]
        one_by_one = np.array([path.evaluate(x)[k] for x in s])
        assert np.allclose(together, one_by_one, atol=1e-12, rtol=0)


@pytest.mark.parametrize("normal", [(0, 0, 0), (1e-12, 0, 0), (0, 1e-300, 0)])
def test_a_normal_too_short_to_give_a_direction_is_zero(normal):
    circle = Segment(circle=CircleSegment(center=(0.5, 0.1, 0.5), normal=normal))
    with pytest.raises(PathGeometryError) as err:
        build_path(make((0.5, 0.0, 0.5), circle))
    assert err.value.code == "TC201" and "zero" in err.value.reason
