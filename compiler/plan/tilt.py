"""The tool-axis bound as a constraint on the null-space motion: a state check and a bias of the null-space input.

The path constraint fixes the tip (a 3D task); the tool's orientation moves in the null space. A state whose tool
axis is tilted beyond its segment's `max_tilt` is rejected (`SampleChecker.tool_tilt`); above NEAR_BOUND of the
bound the planners add to their null-space input a term that turns the axis back, so that a random input rarely
runs into the bound: for the first-order scheme a rate, for the second-order one a spring-damper on the tilt.
"""

from __future__ import annotations

import numpy as np

from tcmpc.model.robot import Robot
from tcmpc.model.scene import Scene
from tcmpc.model.tool_axis import AxisBound, axis_bounds, tilt_and_gradient
from tcmpc.task import model as tm

#: Fraction of a segment's max_tilt [-] above which the null-space input is turned towards less tilt.
NEAR_BOUND = 0.6
#: How fast the first-order bias brings the tilt back below NEAR_BOUND of the bound [1/m of path]; the
#: second-order bias is the critically damped spring of the same rate (stiffness TILT_RATE^2, damping 2 TILT_RATE).
TILT_RATE = 50.0
#: A null-space gradient of the tilt smaller than this [rad/rad] cannot turn the axis: no bias.
_SMALL_GRADIENT = 1e-6


class TiltKeeper:
    """The segments' tool-axis bounds of one task, with the Pinocchio data to evaluate them."""

    def __init__(self, robot: Robot, task: tm.Task, scene: Scene) -> None:
        self.robot = robot
        self.bounds: tuple[AxisBound | None, ...] = axis_bounds(task, scene)
        self.data = robot.model.createData()
        self.active = any(b is not None for b in self.bounds)

    def bound(self, segment: int) -> AxisBound | None:
        return self.bounds[segment] if 0 <= segment < len(self.bounds) else None

    def excess(self, q: np.ndarray, segment: int) -> tuple[float, float] | None:
        """(tilt, max_tilt) [rad] at q when the tilt exceeds the segment's bound, else None."""
        bound = self.bound(segment)
        if bound is None:
            return None
        angle, _ = tilt_and_gradient(self.robot, self.data, q, bound.direction)
        return (angle, bound.max_tilt) if angle > bound.max_tilt else None

    def _null_gradient(
        self, q: np.ndarray, J: np.ndarray, J_pinv: np.ndarray, segment: int
    ) -> tuple[float, np.ndarray, np.ndarray] | None:
        """(the tilt over NEAR_BOUND of the bound [rad], the null-space direction that turns the tilt at a unit rate
        [rad/rad], the tilt's gradient [rad/rad]), or None below NEAR_BOUND."""
        bound = self.bound(segment)
        if bound is None:
            return None
        angle, gradient = tilt_and_gradient(self.robot, self.data, q, bound.direction)
        over = angle - NEAR_BOUND * bound.max_tilt
        if over <= 0.0:
            return None
        null = gradient - J_pinv @ (J @ gradient)
        norm2 = float(null @ null)
        if norm2 < _SMALL_GRADIENT**2:
            return None
        return over, null / norm2, gradient

    def first_order_bias(self, q: np.ndarray, J: np.ndarray, J_pinv: np.ndarray, segment: int) -> np.ndarray:
        """A null-space rate dq/ds [rad/m] that makes the tilt fall at TILT_RATE times its excess over NEAR_BOUND of
        the bound (zero below it)."""
        found = self._null_gradient(q, J, J_pinv, segment)
        if found is None:
            return np.zeros(len(q))
        over, direction, _ = found
        bias: np.ndarray = -TILT_RATE * over * direction
        return bias

    def second_order_bias(
        self, q: np.ndarray, q_prime: np.ndarray, J: np.ndarray, J_pinv: np.ndarray, segment: int
    ) -> np.ndarray:
        """A null-space acceleration d2q/ds2 [rad/m^2]: a critically damped spring that pulls the tilt below
        NEAR_BOUND of the bound (zero below it)."""
        found = self._null_gradient(q, J, J_pinv, segment)
        if found is None:
            return np.zeros(len(q))
        over, direction, gradient = found
        rate = max(float(gradient @ q_prime), 0.0)  # d(tilt)/ds, damped while the tilt grows
        bias: np.ndarray = -(TILT_RATE**2 * over + 2.0 * TILT_RATE * rate) * direction
        return bias
