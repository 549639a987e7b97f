"""Force profiles f_d(s): the ramp is smooth (C2), the profile piecewise linear, the direction the inward normal."""

from __future__ import annotations

import numpy as np
import pytest

from tcmpc.model.forces import ForceProfile, force_magnitude, smoothstep
from tcmpc.task.model import Force


def test_smoothstep_is_c2_with_flat_ends():
    x = np.linspace(0, 1, 100001)
    y = smoothstep(x)
    assert y[0] == 0.0 and y[-1] == 1.0
    h = x[1] - x[0]
    d1 = np.gradient(y, h)
    d2 = np.gradient(d1, h)
    assert abs(d1[0]) < 1e-4 and abs(d1[-1]) < 1e-4 and abs(d2[1]) < 1e-2 and abs(d2[-2]) < 1e-2
    assert np.all(np.diff(y) >= 0)


def test_ramp_rises_holds_and_falls():
    force = Force(normal=10.0, ramp=0.05)
    d = np.array([0.0, 0.025, 0.05, 0.1, 0.2, 0.225, 0.25])
    np.testing.assert_allclose(force_magnitude(force, 0.25, d), [0, 5, 10, 10, 10, 5, 0], atol=1e-12)
    fine = np.linspace(0, 0.25, 25001)
    rate = np.gradient(force_magnitude(force, 0.25, fine), fine)
    assert np.abs(np.diff(rate)).max() < 1.0  # continuous: a jump would be F * 1.875 / ramp = 375 N/m


def test_profile_is_piecewise_linear():
    force = Force(profile=((0.0, 0.0), (0.1, 8.0), (0.2, 8.0), (0.25, 0.0)))
    np.testing.assert_allclose(force_magnitude(force, 0.25, np.array([0.05, 0.15, 0.225])), [4, 8, 4])


def test_direction_is_the_inward_normal(smooth_task):
    from tcmpc.model.paths import build_path

    path = build_path(smooth_task.task)
    forces = ForceProfile(smooth_task, path)
    mid = (path.offsets[1] + path.offsets[2]) / 2
    np.testing.assert_allclose(forces(mid), [10.0, 0.0, 0.0])  # the board's outward normal is -x
    np.testing.assert_allclose(forces(np.array([0.1, path.offsets[1], path.offsets[2], 0.9])), 0.0, atol=1e-12)


def _ramped_force(period: float) -> np.ndarray:
    """10 N built up and released by quintic smoothsteps over 30 ms, held 420 ms, sampled every `period` [s]."""
    t = np.arange(0.0, 0.6, period)
    up = smoothstep((t - 0.05) / 0.03)
    down = 1.0 - smoothstep((t - 0.5) / 0.03)
    return 10.0 * np.minimum(up, down)


@pytest.mark.parametrize("stiffness, damping", [(3e4, 100.0), (1e4, 100.0), (3e4, 0.0)])
def test_penetration_is_the_depth_at_which_the_surface_returns_the_force(stiffness, damping):
    from tcmpc.constants import END_SAMPLES_AT_REST
    from tcmpc.model.forces import penetration

    period = 1e-3
    force = _ramped_force(period)
    depth = penetration(force, stiffness, damping, period)
    returned = stiffness * depth + damping * np.gradient(depth, period)
    assert np.abs(returned - force).max() < 0.01 * force.max()
    # Held for 30 time constants b_s / k_s: relaxed to f / k_s.
    window = int(30 * damping / stiffness / period)
    held = np.array([k >= window and np.all(force[k - window : k + 1] == 10.0) for k in range(len(force))])
    assert held.sum() > 10
    assert np.allclose(depth[held], 10.0 / stiffness, rtol=0.0, atol=1e-12)
    assert not depth[-END_SAMPLES_AT_REST:].any()
    assert np.all(depth >= -1e-15)


def test_penetration_settles_when_the_plan_ends_pressing():
    from tcmpc.constants import END_SAMPLES_AT_REST
    from tcmpc.model.forces import penetration

    period = 1e-3
    force = _ramped_force(period)[:535]  # ends just after the release: the depth has not relaxed
    depth = penetration(force, 3e4, 100.0, period)
    returned = 3e4 * depth + 100.0 * np.gradient(depth, period)
    assert not depth[-END_SAMPLES_AT_REST:].any()
    assert np.all(returned <= force + 0.01 * force.max())  # the surface then returns less, never more
