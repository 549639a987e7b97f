"""The tool-axis bound as a constraint on the null-space motion: a state check and a bias of the null-space input.

The path constraint fixes the tip (a 3D task); the tool's orientation moves in the null space. A state whose tool
axis is tilted beyond its segment's `max_tilt` is rejected (`SampleChecker.tool_tilt`); above NEAR_BOUND of the
bound the planners correct their null-space term along the direction that turns the axis, so that the tilt falls
(whatever the random null-space input and the motion along the path would do to it) and a random input rarely runs
into the bound: for the first-order scheme at a rate, for the second-order one as a critically damped spring.
The correction fades in between NEAR_BOUND and FULL_BOUND of the bound (a quintic smoothstep of the tilt): switched
on at once, it would turn the joint path a corner where the tilt reaches NEAR_BOUND (first order: q' jumps; second
order: q'' jumps), and the time law slows the tool down at every such corner, off a segment's speed target.
"""

from __future__ import annotations

import numpy as np

from tcmpc.model.forces import smoothstep
from tcmpc.model.robot import Robot
from tcmpc.model.scene import Scene
from tcmpc.model.tool_axis import AxisBound, axis_bounds, tilt, tilt_and_gradient, tool_axis
from tcmpc.task import model as tm

#: Fraction of a segment's max_tilt [-] above which the null-space input is turned towards less tilt ...
NEAR_BOUND = 0.4
#: ... fully from this fraction on [-] (in between in part, so that the joint path stays smooth). The band ends
#: where a correction switched on at once began (60 %): above it, a tight bound (panda_wipe's 2.5 deg) leaves the
#: tree too little room (seed 0: no plan in 15 s CPU against 3 s).
FULL_BOUND = 0.6
#: How fast the first-order correction brings the tilt back below NEAR_BOUND of the bound [1/m of path]; the
#: second-order one is the critically damped spring of the same rate (stiffness TILT_RATE^2, damping 2 TILT_RATE).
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
        angle = tilt(tool_axis(self.robot, self.data, q), bound.direction)
        return (angle, bound.max_tilt) if angle > bound.max_tilt else None

    def _null_gradient(
        self, q: np.ndarray, J: np.ndarray, J_pinv: np.ndarray, segment: int
    ) -> tuple[float, float, np.ndarray, np.ndarray] | None:
        """(the tilt over NEAR_BOUND of the bound [rad], the correction's weight [-] (0 at NEAR_BOUND, 1 from
        FULL_BOUND on), the null-space direction that turns the tilt at a unit rate [rad/rad], the tilt's gradient
        [rad/rad]), or None below NEAR_BOUND."""
        bound = self.bound(segment)
        if bound is None:
            return None
        # The axis alone is cheap; the gradient needs the Jacobian, only above NEAR_BOUND.
        over = tilt(tool_axis(self.robot, self.data, q), bound.direction) - NEAR_BOUND * bound.max_tilt
        if over <= 0.0:
            return None
        _, gradient = tilt_and_gradient(self.robot, self.data, q, bound.direction)
        null = gradient - J_pinv @ (J @ gradient)
        norm2 = float(null @ null)
        if norm2 < _SMALL_GRADIENT**2:
            return None
        weight = float(smoothstep(over / ((FULL_BOUND - NEAR_BOUND) * bound.max_tilt)))
        return over, weight, null / norm2, gradient

    def first_order_null(
        self, q: np.ndarray, J: np.ndarray, J_pinv: np.ndarray, segment: int, range_term: np.ndarray, null: np.ndarray
    ) -> np.ndarray:
        """The null-space term of a first-order step dq/ds = range_term + null [rad/m], corrected above FULL_BOUND of
        the bound so that the tilt falls at least at TILT_RATE times its excess over NEAR_BOUND (in part between the
        two, unchanged below)."""
        found = self._null_gradient(q, J, J_pinv, segment)
        if found is None:
            return null
        over, weight, direction, gradient = found
        return _at_most(null, direction, float(gradient @ (range_term + null)), -TILT_RATE * over, weight)

    def second_order_null(
        self,
        q: np.ndarray,
        q_prime: np.ndarray,
        J: np.ndarray,
        J_pinv: np.ndarray,
        segment: int,
        range_term: np.ndarray,
        null: np.ndarray,
    ) -> np.ndarray:
        """The null-space term of a second-order step d2q/ds2 = range_term + null [rad/m^2], corrected above
        FULL_BOUND of the bound so that the tilt is pulled back at least as by a critically damped spring of rate
        TILT_RATE about NEAR_BOUND (in part between the two, unchanged below)."""
        found = self._null_gradient(q, J, J_pinv, segment)
        if found is None:
            return null
        over, weight, direction, gradient = found
        target = -(TILT_RATE**2 * over + 2.0 * TILT_RATE * float(gradient @ q_prime))
        return _at_most(null, direction, float(gradient @ (range_term + null)), target, weight)


def _at_most(null: np.ndarray, direction: np.ndarray, rate: float, target: float, weight: float) -> np.ndarray:
    """`null` moved along `direction` (which changes the tilt's rate one for one) so that the rate is at most
    `target`, by `weight` [0, 1] of the way: unchanged when it already is."""
    if rate <= target:
        return null
    corrected: np.ndarray = null + weight * (target - rate) * direction
    return corrected
