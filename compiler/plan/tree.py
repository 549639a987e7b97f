"""The planning tree: vertices on leaves, the edges that reach them, nearest-neighbour queries."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .edges import Edge


@dataclass
class Vertex:
    """A vertex on leaf `leaf`: configuration q [rad], time t [s], the edge from its parent (None at the root).

    Second-order vertices also carry q' = dq/ds (`q_prime`) and s-dot [m/s].
    """

    q: np.ndarray
    leaf: int
    t: float
    parent: int
    edge: Edge | None
    w_end: np.ndarray
    q_prime: np.ndarray | None = None
    sdot: float = 0.0


class Tree:
    """Vertices grown from one root; a configuration array per leaf for nearest-neighbour search."""

    def __init__(self, root: Vertex, n_leaves: int, weights: np.ndarray) -> None:
        self.vertices: list[Vertex] = []
        self.by_leaf: list[list[int]] = [[] for _ in range(n_leaves)]
        self._q_by_leaf: list[list[np.ndarray]] = [[] for _ in range(n_leaves)]
        self.weights = weights
        self.add(root)

    def add(self, vertex: Vertex) -> int:
        index = len(self.vertices)
        self.vertices.append(vertex)
        self.by_leaf[vertex.leaf].append(index)
        self._q_by_leaf[vertex.leaf].append(vertex.q)
        return index

    def __len__(self) -> int:
        return len(self.vertices)

    @property
    def leaves_reached(self) -> list[int]:
        return [k for k, v in enumerate(self.by_leaf) if v]

    def nearest(self, leaf: int, q: np.ndarray) -> int:
        """The vertex on `leaf` nearest to q (weighted joint distance)."""
        candidates = self._q_by_leaf[leaf]
        d = (np.abs(np.asarray(candidates) - q) * self.weights).sum(axis=1)
        return self.by_leaf[leaf][int(np.argmin(d))]

    def branch(self, index: int) -> list[Vertex]:
        """The vertices from the root to `index`, in order."""
        out = []
        while index >= 0:
            out.append(self.vertices[index])
            index = out[-1].parent
        return out[::-1]
