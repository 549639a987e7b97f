"""The edges of a planning tree: what kind of motion each is, and its samples, fixed once made.

An edge is a subpath between two vertices. First-order edges (`Edge`) carry the joint path and the planner's
timing; second-order edges (`SecondOrderEdge`, the state-time planner's) carry the state along it as well. Both are
frozen and their arrays read-only: a later step that needs an edge changed builds a new one
(`dataclasses.replace`).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from enum import Enum

import numpy as np


class MotionKind(Enum):
    """What an edge does along the task path."""

    #: Along the path to the next leaf (s increasing).
    FORWARD = "forward"
    #: Along the path to the previous leaf (s decreasing).
    BACKWARD = "backward"
    #: On one leaf: the tip stays, the joints move in the null space.
    SELF_MOTION = "self-motion"
    #: On one leaf, standing still while time passes (moving obstacles only).
    WAIT = "wait"
    #: On one leaf, a self-motion to a given configuration (joining two trees, or merging self-motions).
    CLOSURE = "closure"
    #: Second order in state-time space: constant s-ddot to the next leaf, or reversing to the leaf behind.
    SECOND_ORDER = "second order"

    @property
    def on_one_leaf(self) -> bool:
        """The tip stands still on its leaf: every such edge ends at rest."""
        return self in (MotionKind.SELF_MOTION, MotionKind.WAIT, MotionKind.CLOSURE)


def _read_only(edge: object) -> None:
    for f in fields(edge):  # type: ignore[arg-type]
        value = getattr(edge, f.name)
        if isinstance(value, np.ndarray):
            value.flags.writeable = False


@dataclass(frozen=True)
class Edge:
    """A subpath from one vertex to a new one: samples s [m], q [rad] (shape (m+1, nq)), t [s].

    `w_end` is the residual input the edge ended with (a forward edge after it starts from it, so that the joint
    path turns smoothly there).
    """

    kind: MotionKind
    leaf_from: int
    leaf_to: int
    s: np.ndarray
    q: np.ndarray
    t: np.ndarray
    w_end: np.ndarray

    def __post_init__(self) -> None:
        _read_only(self)

    @property
    def end(self) -> np.ndarray:
        return self.q[-1]


@dataclass(frozen=True)
class SecondOrderEdge(Edge):
    """An edge of the state-time tree: the first-order samples and the state at each of them.

    `sdot` [m/s], `sddot` [m/s^2] (shape (m+1,)), `qd` [rad/s], `qdd` [rad/s^2], `q_prime` = dq/ds [rad/m] (shape
    (m+1, nq)), `tau` [Nm] (every joint of the full model, shape (m+1, nv)). `reversal`: the motion turned around
    inside the edge (s-dot = 0 there). `continues`: the edge leaves a rest the way the edge before it came (q'
    continuous there), so the path need not stop at its start.
    """

    sdot: np.ndarray
    sddot: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    q_prime: np.ndarray
    reversal: bool = False
    continues: bool = False
