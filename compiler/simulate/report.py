"""What a simulated run shows against its plan: figures, the task's tolerances, simulation.json and plots.

Figures: the tip error |tip - tip_ref| over the plan (tip_ref the references' tool tip, the plan's tip column: on
the path, or inside a pressed surface as deep as it returns f_d), in free space and in contact; the contact force
against the plan's f_d (relative error where f_d >= simulation.tolerance.force_floor); when each contact is made
and broken (the normal force above CONTACT_FORCE) against the plan (f_d above the same threshold); joint torques
against their limits; any contact of the robot with another obstacle.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tcmpc.constants import CONTACT_FORCE

from .replay import Replay

FILE = "simulation.json"
MODEL_FILE = "model.xml"
FORMAT = 1
#: Two contact intervals closer than this [s] are one (a force that flickers about CONTACT_FORCE).
CONTACT_GAP = 0.005
#: A simulated contact within this time [s] of a planned one belongs to it.
CONTACT_WINDOW = 0.05
_METADATA = {"Software": None}


@dataclass(frozen=True)
class Exceeded:
    """A tolerance of the task that the run exceeds: which, its bound, the value."""

    name: str
    bound: float
    value: float

    def __str__(self) -> str:
        return f"simulation.tolerance.{self.name} = {self.bound:.4g} exceeded: {self.value:.4g}"


def _intervals(on: np.ndarray, t: np.ndarray) -> list[tuple[float, float]]:
    """[(first, last) time] of the runs where `on`, runs closer than CONTACT_GAP merged."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], on.astype(int), [0]])))
    runs: list[tuple[float, float]] = []
    for a, b in zip(edges[::2], edges[1::2]):
        first, last = float(t[a]), float(t[b - 1])
        if runs and first - runs[-1][1] < CONTACT_GAP:
            runs[-1] = (runs[-1][0], last)
        else:
            runs.append((first, last))
    return runs


def _contact_events(
    planned: list[tuple[float, float]], simulated: list[tuple[float, float]]
) -> tuple[list[dict], set[int]]:
    """Each planned contact with the simulated ones within CONTACT_WINDOW of it: made (first start) and broken (last
    end) against the plan [s], None when nothing touched there; and the indices of the simulated ones matched."""
    events: list[dict] = []
    matched: set[int] = set()
    for first, last in planned:
        near = [k for k, (a, b) in enumerate(simulated) if b >= first - CONTACT_WINDOW and a <= last + CONTACT_WINDOW]
        matched.update(near)
        if not near:
            events.append({"planned": [first, last], "simulated": None, "made": None, "broken": None, "pieces": 0})
            continue
        made, broken = simulated[near[0]][0], simulated[near[-1]][1]
        events.append(
            {
                "planned": [first, last],
                "simulated": [made, broken],
                "made": made - first,
                "broken": broken - last,
                "pieces": len(near),
            }
        )
    return events, matched


def _error_stats(error: np.ndarray, t: np.ndarray) -> dict:
    if not len(error):
        return {"samples": 0}
    k = int(np.argmax(error))
    return {
        "samples": len(error),
        "max": float(error[k]),
        "rms": float(np.sqrt(np.mean(error**2))),
        "at": float(t[k]),
    }


def _surface_figures(run: Replay, k: int, floor: float) -> dict:
    plan = run.plan
    pair = run.model.pairs[k]
    inward = -np.asarray(next(s for s in plan.task.scene.surfaces if s.name == pair.surface).normal, dtype=float)
    inward /= np.linalg.norm(inward)
    desired = np.clip(plan.force @ inward, 0.0, None)
    # Only this surface's rows: the plan's force lies along its normal there.
    mine = np.linalg.norm(plan.force, axis=1) > 0
    mine &= np.abs(plan.force @ inward) >= 0.999 * np.linalg.norm(plan.force, axis=1)
    desired = np.where(mine, desired, 0.0)
    force = run.normal_force[:, k]
    counted = desired >= floor
    relative = np.abs(force[counted] - desired[counted]) / desired[counted]
    # The plan's contact by the same threshold as the simulated one: a force released at rest stays below
    # CONTACT_FORCE for the last fifth of its smoothstep, which is not a contact to be matched.
    planned = _intervals(desired > CONTACT_FORCE, plan.t)
    simulated = _intervals(force > CONTACT_FORCE, plan.t)
    events, matched = _contact_events(planned, simulated)
    force_figures: dict = {"samples": int(counted.sum())}
    if counted.any():
        worst = int(np.argmax(relative))
        force_figures |= {
            "mean_relative_error": float(relative.mean()),
            "max_relative_error": float(relative[worst]),
            "at": float(plan.t[counted][worst]),
            "mean_force": float(force[counted].mean()),
            "mean_desired": float(desired[counted].mean()),
        }
    return {
        "surface": pair.surface,
        "stiffness": pair.stiffness,
        "damping": pair.damping,
        "friction": pair.friction,
        "mujoco_solref": list(pair.solref),
        "force": force_figures,
        "max_depth": float(run.depth[:, k].max()) if len(run.depth) else 0.0,
        "max_tangential_force": float(run.tangential_force[:, k].max()) if len(run.depth) else 0.0,
        "contacts_planned": len(planned),
        "contacts_simulated": len(simulated),
        "contacts_unplanned": [list(c) for k, c in enumerate(simulated) if k not in matched],
        "contacts": events,
    }


def figures(run: Replay) -> dict:
    """Everything simulation.json records about a run (plain numbers, SI units)."""
    plan, tolerance = run.plan, run.plan.task.simulation.tolerance
    error = np.linalg.norm(run.tip - plan.tip, axis=1)
    in_contact = np.linalg.norm(plan.force, axis=1) > 0
    limits = plan.robot.full_limits.torque
    ratio = np.abs(run.torque).max(axis=0) / limits
    gains = run.gains
    return {
        "format": FORMAT,
        "plan": {"rate": plan.rate, "samples": len(plan.t), "duration": float(plan.t[-1] - plan.t[0])},
        "controller": {
            "kind": gains.kind.value,
            "stiffness": [float(x) for x in gains.stiffness],
            "damping": None if gains.damping is None else [float(x) for x in gains.damping],
            "damping_ratio": gains.damping_ratio,
            "feed_forward": gains.feed_forward,
            "timestep": run.model.timestep,
        },
        "tip_error": {
            "all": _error_stats(error, plan.t),
            "free": _error_stats(error[~in_contact], plan.t[~in_contact]),
            "contact": _error_stats(error[in_contact], plan.t[in_contact]),
        },
        "surfaces": [_surface_figures(run, k, tolerance.force_floor) for k in range(len(run.model.pairs))],
        "contact_force_threshold": CONTACT_FORCE,
        "torques": {
            name: {"max": float(np.abs(run.torque[:, j]).max()), "limit": float(limits[j]), "ratio": float(ratio[j])}
            for j, name in enumerate(plan.robot.joint_names)
        },
        "torques_within_limits": bool(np.all(ratio <= 1.0)),
        "other_contacts": [
            {"robot": c.robot_geom, "obstacle": c.obstacle, "first": c.first, "last": c.last, "depth": c.depth}
            for c in run.other_contacts
        ],
    }


def exceeded(run: Replay, content: dict) -> list[Exceeded]:
    """The task's simulation tolerances that the run exceeds (a contact planned but not made, or made far from any
    planned one, exceeds the contact timing tolerance)."""
    tolerance = run.plan.task.simulation.tolerance
    out = []
    if tolerance.tip_error is not None and content["tip_error"]["all"]["max"] > tolerance.tip_error:
        out.append(Exceeded("tip_error", tolerance.tip_error, content["tip_error"]["all"]["max"]))
    for surface in content["surfaces"]:
        force = surface["force"]
        if tolerance.force_error is not None and force.get("max_relative_error", 0.0) > tolerance.force_error:
            out.append(Exceeded("force_error", tolerance.force_error, force["max_relative_error"]))
        mean = force.get("mean_relative_error", 0.0)
        if tolerance.force_error_mean is not None and mean > tolerance.force_error_mean:
            out.append(Exceeded("force_error_mean", tolerance.force_error_mean, mean))
        if tolerance.contact_timing is not None:
            timing = [
                float("inf") if e[k] is None else abs(e[k]) for e in surface["contacts"] for k in ("made", "broken")
            ]
            if surface["contacts_unplanned"]:
                timing.append(float("inf"))
            if timing and max(timing) > tolerance.contact_timing:
                out.append(Exceeded("contact_timing", tolerance.contact_timing, max(timing)))
    return out


def _rounded(value):
    """Numbers to 9 significant digits: the file reads the same on every run of the same plan."""
    if isinstance(value, float):
        return float(f"{value:.9g}")
    if isinstance(value, dict):
        return {k: _rounded(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_rounded(v) for v in value]
    return value


def write_report(run: Replay, content: dict, failures: list[Exceeded], folder: Path) -> list[str]:
    """simulation.json, model.xml and the plots into `folder` (created); returns the file names written."""
    folder.mkdir(parents=True, exist_ok=True)
    record = dict(content) | {"tolerances_exceeded": [str(f) for f in failures], "passed": not failures}
    (folder / FILE).write_text(json.dumps(_rounded(record), indent=1, allow_nan=False) + "\n", encoding="utf-8")
    (folder / MODEL_FILE).write_text(run.model.xml, encoding="utf-8")
    return [FILE, MODEL_FILE, *write_plots(run, folder)]


def _shade_contact(ax, t: np.ndarray, on: np.ndarray) -> None:
    for first, last in _intervals(on, t):
        ax.axvspan(first, last, color="0.92", lw=0)


def write_plots(run: Replay, folder: Path) -> list[str]:
    """tip_error.png, force.png and torques.png (planned contact shaded)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plan = run.plan
    t = plan.t
    contact = np.linalg.norm(plan.force, axis=1) > 0
    written = []

    fig, ax = plt.subplots(figsize=(8, 3))
    _shade_contact(ax, t, contact)
    ax.plot(t, 1000 * np.linalg.norm(run.tip - plan.tip, axis=1), lw=1, color="C0")
    ax.set(xlabel="time [s]", ylabel="tip error [mm]", title="simulated tip error |tip - tip_ref| (contact shaded)")
    fig.tight_layout()
    fig.savefig(folder / "tip_error.png", dpi=90, metadata=_METADATA)
    plt.close(fig)
    written.append("tip_error.png")

    if run.model.pairs:
        fig, ax = plt.subplots(figsize=(8, 3))
        _shade_contact(ax, t, contact)
        ax.plot(t, np.linalg.norm(plan.force, axis=1), lw=1.5, color="k", label="planned f_d")
        for k, pair in enumerate(run.model.pairs):
            ax.plot(t, run.normal_force[:, k], lw=1, label=f"normal force on {pair.surface}")
            if pair.friction > 0:
                ax.plot(t, run.tangential_force[:, k], lw=1, ls="--", label=f"friction on {pair.surface}")
        ax.set(xlabel="time [s]", ylabel="force [N]", title="simulated contact force against the plan")
        ax.legend(loc="upper right", fontsize="small")
        fig.tight_layout()
        fig.savefig(folder / "force.png", dpi=90, metadata=_METADATA)
        plt.close(fig)
        written.append("force.png")

    names = plan.robot.joint_names
    fig, axes = plt.subplots(len(names), 1, figsize=(8, 1.2 * len(names) + 1), sharex=True, squeeze=False)
    limits = plan.robot.full_limits.torque
    for j, (ax, name) in enumerate(zip(axes[:, 0], names)):
        ax.plot(t, plan.tau[:, j], lw=1, color="0.5", label="plan tau_ff")
        ax.plot(t, run.torque[:, j], lw=1, color="C0", label="commanded")
        ax.axhline(limits[j], color="C3", lw=0.8)
        ax.axhline(-limits[j], color="C3", lw=0.8)
        ax.set_ylabel(f"{name} [Nm]")
    axes[0, 0].legend(loc="upper right", fontsize="small")
    axes[0, 0].set_title("joint torques: commanded against the plan's feed-forward and the limits")
    axes[-1, 0].set_xlabel("time [s]")
    fig.tight_layout()
    fig.savefig(folder / "torques.png", dpi=90, metadata=_METADATA)
    plt.close(fig)
    written.append("torques.png")
    return written
