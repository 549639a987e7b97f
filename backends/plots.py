"""plots/: the figures a user of the whiteboard experiments looks at, as PNG files.

torques.png (per joint, with the limits), velocities.png (with the limits), time_history.png (s(t)),
task_error.png (|k(q) - y_d(s)|) and force.png (the desired contact force). Rest phases are shaded.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tcmpc.trajectory import Trajectory

FOLDER = "plots"
_METADATA = {"Software": None}


def _figure(rows: int):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(rows, 1, figsize=(8, 1.6 * rows + 1.0), sharex=True, squeeze=False)
    return plt, fig, axes[:, 0]


def _shade_rest(ax, trajectory: Trajectory) -> None:
    rest = trajectory.rest.astype(int)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], rest, [0]])))
    for a, b in zip(edges[::2], edges[1::2]):
        ax.axvspan(trajectory.t[a], trajectory.t[min(b, len(trajectory.t) - 1)], color="0.92", lw=0)


def _save(plt, fig, path: Path) -> None:
    fig.tight_layout()
    fig.savefig(path, dpi=90, metadata=_METADATA)
    plt.close(fig)


def write_plots(
    trajectory: Trajectory, folder: Path, *, torque_limits: np.ndarray, velocity_limits: np.ndarray, title: str
) -> list[str]:
    """Write the figures into folder/plots; returns the file names written (relative to `folder`)."""
    out = folder / FOLDER
    out.mkdir(exist_ok=True)
    tr = trajectory
    names = tr.joint_names
    written = []
    for kind, values, limits, unit in (
        ("torques", tr.tau, torque_limits, "Nm"),
        ("velocities", tr.qd, velocity_limits, "rad/s"),
    ):
        plt, fig, axes = _figure(len(names))
        for ax, j in zip(axes, range(len(names))):
            _shade_rest(ax, tr)
            ax.plot(tr.t, values[:, j], lw=1.2)
            ax.axhline(limits[j], color="tab:red", lw=0.8, ls="--")
            ax.axhline(-limits[j], color="tab:red", lw=0.8, ls="--")
            ax.set_ylabel(f"{names[j]} [{unit}]")
        axes[0].set_title(f"{title}: joint {kind} and their limits")
        axes[-1].set_xlabel("t [s]")
        _save(plt, fig, out / f"{kind}.png")
        written.append(f"{FOLDER}/{kind}.png")
    error = np.where(tr.segment >= 0, np.linalg.norm(tr.tip - tr.tip_d, axis=1), np.nan)
    # name, values, axis label, title, rest shaded, line width
    for kind, values, ylabel, what, shade, lw in (
        ("time_history", tr.s, "s [m]", "time history s(t)", True, 1.2),
        ("task_error", error * 1e6, "|k(q) - y_d(s)| [um]", "task error", False, 1.0),
        ("force", np.linalg.norm(tr.force, axis=1), "|f_d| [N]", "desired contact force", True, 1.2),
    ):
        plt, fig, axes = _figure(1)
        if shade:
            _shade_rest(axes[0], tr)
        axes[0].plot(tr.t, values, lw=lw)
        axes[0].set_ylabel(ylabel)
        axes[0].set_xlabel("t [s]")
        axes[0].set_title(f"{title}: {what}")
        _save(plt, fig, out / f"{kind}.png")
        written.append(f"{FOLDER}/{kind}.png")
    return written
