"""Force profiles f_d(s): the ramp is smooth (C2), the profile piecewise linear, the direction the inward normal."""

from __future__ import annotations

import numpy as np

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
