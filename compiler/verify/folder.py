"""`tcmpc verify`: a plan folder re-checked as a gate, file by file, before its physical certificate.

In order: plan.json is a complete manifest; every file it lists exists with its sha256 and size; task.yaml is the
task it was built for (its sha256); trajectory.csv has exactly the declared columns, finite numbers, time from 0
at the declared rate, rows as plan.json describes them (segments, rest, phases, duration) and tip columns that
are the forward kinematics of q and the path at s; plan.h / plan.c, references.txt and the FMU's table hold the
same numbers (parsed back); then the certificate is recomputed from the task copy and the table, and plan.json's
certificate figures must be the recomputed ones. A failure of any step raises FolderRejected naming the file,
the check and the first offending row or key; a plan whose certificate fails is returned with its failures.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import NoReturn

import numpy as np

from tcmpc.errors import TcmpcError, UsageError
from tcmpc.model.workcell import Workcell, build_workcell
from tcmpc.task.loader import parse_task
from tcmpc.trajectory import Trajectory

from .certificate import Certificate, certify
from .contact import pressing_in_place
from .context import tip_positions
from .exports_check import C_HEADER, C_SOURCE, EXPORT_CHECKS
from .gate import FolderRejected, Gate, GateFailure
from .manifest_check import Declared, read_declared
from .meshes import mesh_triangles
from .plan_file import FILE, SIMULATION_FOLDER, TASK_COPY, expand_runs, read_manifest, sha256
from .result import CertificateUnsupported
from .table_check import CSV, read_table
from .tolerances import REST_VELOCITY

#: Largest difference between an exported tip column and its recomputation [m].
TIP_TOLERANCE = 1e-9
#: Largest difference between an exported desired force and the task's force profile [N].
FORCE_TOLERANCE = 1e-9
#: How far past its segment's end a sample's s may lie (a sample on a junction belongs to either side) [m].
SEGMENT_TOLERANCE = 1e-9

#: What loading a task copy that lints clean in the build but was rewritten since may still raise: it becomes a
#: failure of the task copy, not a traceback.
_ESCAPES = (ValueError, TypeError, KeyError, IndexError, AttributeError, OverflowError, RecursionError, OSError)


def _reject(failures: list[GateFailure]) -> None:
    if failures:
        raise FolderRejected(tuple(failures))


def _fail(file: str, gate: Gate, where: str, detail: str) -> NoReturn:
    raise FolderRejected((GateFailure(file, gate, where, detail),))


def check_files(folder: Path, declared: Declared) -> list[GateFailure]:
    """Every listed file exists with its sha256 and size; task.yaml has the task's sha256."""
    failures = []
    for name, (digest, size) in declared.files.items():
        path = folder / name
        if not path.is_file():
            failures.append(GateFailure(name, Gate.FILE_HASH, f"{FILE} files.{name}", "listed but missing"))
        elif path.stat().st_size != size or sha256(path) != digest:
            failures.append(
                GateFailure(name, Gate.FILE_HASH, f"{FILE} files.{name}.sha256", "the file differs from the one built")
            )
    task = folder / TASK_COPY
    if not task.is_file():
        failures.append(GateFailure(TASK_COPY, Gate.TASK_HASH, "file", "missing"))
    elif sha256(task) != declared.task_sha256:
        failures.append(
            GateFailure(TASK_COPY, Gate.TASK_HASH, f"{FILE} task.sha256", "the task differs from the one built")
        )
    return failures


def check_unlisted(folder: Path, declared: Declared) -> list[GateFailure]:
    """No file in the folder that plan.json does not list (a listing removed while its file stays); what `tcmpc
    simulate` wrote into its subfolder is not the plan's."""
    known = set(declared.files) | {FILE, TASK_COPY}
    present = sorted(
        p.relative_to(folder).as_posix()
        for p in folder.rglob("*")
        if p.is_file() and p.relative_to(folder).parts[0] != SIMULATION_FOLDER
    )
    return [
        GateFailure(name, Gate.FILE_HASH, f"{FILE} files", "is in the folder but not listed")
        for name in present
        if name not in known
    ][:1]


def column_units(joints: tuple[str, ...]) -> list[str]:
    """The unit of each column of the table (the format of trajectory.csv), in order."""
    units = ["s", "m"]
    for unit in ("rad", "rad/s", "rad/s2", "N.m"):
        units += [unit] * len(joints)
    return units + ["m"] * 6 + ["N"] * 3


def check_described(cell: Workcell, content: dict) -> list[GateFailure]:
    """What plan.json states about the task, the robot and the columns is what the task copy gives."""
    task, robot = cell.task, cell.robot
    expected = {
        "task.name": task.title,
        "task.file": TASK_COPY,
        "robot.name": robot.name,
        "robot.active_joints": list(robot.active_joints),
        "robot.frozen": {n: float(robot.frozen_q[robot.joint_names.index(n)]) for n in task.robot.frozen},
        "time_law.torque_margin": task.time_law.torque_margin,
        "time_law.force_rate": task.time_law.force_rate,
    }
    for k, unit in enumerate(column_units(robot.joint_names)):
        expected[f"columns[{k}].unit"] = unit
    failures = []
    for key, value in expected.items():
        node: object = content
        for part in key.replace("[", ".").replace("]", "").split("."):
            node = node.get(part) if isinstance(node, dict) else (node[int(part)] if isinstance(node, list) else None)
        if first_difference(node, value, key) is not None:
            failures.append(GateFailure(FILE, Gate.FIGURES, key, f"is {node!r}, the task copy gives {value!r}"))
    return failures[:1]


def load_cell(folder: Path, declared: Declared) -> Workcell:
    """The workcell of the task copy (its URDF with its meshes and its SRDF, if any, from the folder's robot/)."""
    try:
        text = (folder / TASK_COPY).read_text()
    except (OSError, UnicodeDecodeError) as exc:
        _fail(TASK_COPY, Gate.TASK_LOADS, "file", f"cannot be read ({exc})")
    try:
        task, diagnostics = parse_task(text, str(folder / TASK_COPY))
    except _ESCAPES as exc:
        _fail(TASK_COPY, Gate.TASK_LOADS, "task", f"does not load ({type(exc).__name__}: {exc})")
    if task is None:
        first = diagnostics[0] if diagnostics else "no task"
        _fail(TASK_COPY, Gate.TASK_LOADS, "task", f"does not load ({first})")
    robot = task.robot
    if robot.urdf is not None:  # the build copied it, with its meshes beside it
        robot = replace(robot, urdf=str(folder / "robot" / Path(robot.urdf).name), package_path=())
    if robot.srdf is not None:
        robot = replace(robot, srdf=str(folder / "robot" / Path(robot.srdf).name))
    task = replace(task, robot=robot)
    try:
        cell = build_workcell(task)
    except (TcmpcError, *_ESCAPES) as exc:
        _fail(TASK_COPY, Gate.TASK_LOADS, "task", f"does not build ({exc})")
    if cell.robot.joint_names != declared.joints:
        _fail(FILE, Gate.MANIFEST, "robot.joints", f"are not the joints of the task's robot, {cell.robot.joint_names}")
    return cell


def trajectory_of(declared: Declared, values: np.ndarray) -> Trajectory:
    """The trajectory of the table's values and plan.json's segments, phases and rest runs."""
    n, nq = values.shape[0], len(declared.joints)
    phase = np.zeros(n, dtype=int)
    for k, (_, first, last) in enumerate(declared.phases):
        phase[first : last + 1] = k
    q, qd, qdd, tau = (values[:, 2 + k * nq : 2 + (k + 1) * nq] for k in range(4))
    tail = 2 + 4 * nq
    return Trajectory(
        declared.joints,
        declared.rate,
        values[:, 0],
        values[:, 1],
        q,
        qd,
        qdd,
        tau,
        values[:, tail : tail + 3],
        values[:, tail + 3 : tail + 6],
        values[:, tail + 6 : tail + 9],
        expand_runs([list(r) for r in declared.segments], n),
        phase,
        tuple(label for label, _, _ in declared.phases),
        expand_runs([list(r) for r in declared.rest], n).astype(bool),
    )


def check_rows(cell: Workcell, declared: Declared, content: dict, tr: Trajectory) -> list[GateFailure]:
    """Segments that hold each sample's s, rest where plan.json says so, phase times and duration of the table."""
    failures = []
    offsets, count = cell.path.offsets, len(cell.task.task.path)
    for first, last, segment in declared.segments:
        if not -1 <= segment < count:
            failures.append(
                GateFailure(FILE, Gate.ROWS, f"segments rows {first}..{last}", f"no segment {segment} in the path")
            )
            continue
        if segment < 0:
            continue
        s = tr.s[first : last + 1]
        off = np.flatnonzero(
            (s < offsets[segment] - SEGMENT_TOLERANCE) | (s > offsets[segment + 1] + SEGMENT_TOLERANCE)
        )
        if len(off):
            k = first + int(off[0])
            failures.append(
                GateFailure(
                    FILE,
                    Gate.ROWS,
                    f"segments rows {first}..{last} (sample {k})",
                    f"s = {float(tr.s[k])!r} m is not on segment {segment} ({offsets[segment]:.4f} .. "
                    f"{offsets[segment + 1]:.4f} m)",
                )
            )
    # A force built up or released at rest moves the reference into the compliant surface, not along the path.
    moving = np.flatnonzero(tr.rest & (np.abs(tr.qd).max(axis=1) > REST_VELOCITY) & ~pressing_in_place(cell.robot, tr))
    if len(moving):
        k = int(moving[0])
        failures.append(GateFailure(FILE, Gate.ROWS, f"rest (sample {k})", "marks a sample where the robot moves"))
    for k, phase in enumerate(content["phases"]):
        for key, row in (("start", phase["first_row"]), ("end", phase["last_row"])):
            if phase.get(key) != float(tr.t[row]):
                failures.append(
                    GateFailure(
                        FILE, Gate.ROWS, f"phases[{k}].{key}", f"is not the time of row {row}, {float(tr.t[row])!r} s"
                    )
                )
    if declared.duration != tr.duration:
        failures.append(GateFailure(FILE, Gate.FIGURES, "duration", f"is not the table's {tr.duration!r} s"))
    return failures


def check_tip(cell: Workcell, tr: Trajectory) -> list[GateFailure]:
    """tip_x..z are the forward kinematics of q, tip_d_x..z the path at s."""
    failures = []
    for name, exported, recomputed in (
        ("tip", tr.tip, tip_positions(cell.robot, tr)),
        ("tip_d", tr.tip_d, cell.path(tr.s)),
    ):
        off = np.argwhere(~(np.abs(exported - recomputed) <= TIP_TOLERANCE))
        if len(off):
            k, j = (int(x) for x in off[0])
            what = "forward kinematics of q" if name == "tip" else "the path y_d(s)"
            failures.append(
                GateFailure(
                    CSV,
                    Gate.TIP,
                    f"row {k + 2}, column {name}_{'xyz'[j]}",
                    f"{float(exported[k, j])!r} m is not {what}, {float(recomputed[k, j])!r} m",
                )
            )
    return failures


def check_force(cell: Workcell, tr: Trajectory) -> list[GateFailure]:
    """force_x..z are the task's force profile at (s, segment) wherever the robot moves; at rest, where a force is
    built up or released, they point along the profile of the segment there or a neighbouring one, no larger."""
    last = len(cell.task.task.path) - 1
    profile = cell.forces(tr.s, tr.segment)
    off = ~(np.abs(tr.force - profile) <= FORCE_TOLERANCE).all(axis=1) & ~tr.rest
    around = np.stack([cell.forces(tr.s, np.clip(tr.segment + d, 0, last)) for d in (-1, 0, 1)])
    strongest = around[np.argmax(np.linalg.norm(around, axis=2), axis=0), np.arange(len(tr))]
    magnitude = np.linalg.norm(tr.force, axis=1)
    outside = (magnitude > np.linalg.norm(strongest, axis=1) + FORCE_TOLERANCE) | (
        np.linalg.norm(np.cross(tr.force, strongest), axis=1) > FORCE_TOLERANCE * np.maximum(1.0, magnitude)
    )
    wrong = np.flatnonzero(off | (outside & tr.rest))
    if not len(wrong):
        return []
    k = int(wrong[0])
    return [
        GateFailure(
            CSV,
            Gate.FORCE,
            f"row {k + 2}, columns force_x..z",
            f"{tr.force[k].tolist()} N is not the task's force {profile[k].tolist()} N at s = {float(tr.s[k])!r} m",
        )
    ]


def check_exports(folder: Path, declared: Declared, values: np.ndarray) -> list[GateFailure]:
    """Every exported copy of the table that plan.json lists holds the table's numbers."""
    failures = []
    for name, check in EXPORT_CHECKS.items():
        if name in declared.files or (name == C_SOURCE and C_HEADER in declared.files):
            failures += check(folder, declared, values)
    return failures


def first_difference(recorded: object, recomputed: object, key: str = "certificate") -> str | None:
    """The first key where two JSON values differ, or None."""
    if isinstance(recorded, dict) and isinstance(recomputed, dict):
        for name in list(recomputed) + [k for k in recorded if k not in recomputed]:
            if name not in recorded or name not in recomputed:
                return f"{key}.{name}"
            found = first_difference(recorded[name], recomputed[name], f"{key}.{name}")
            if found:
                return found
        return None
    if isinstance(recorded, list) and isinstance(recomputed, list):
        if len(recorded) != len(recomputed):
            return key
        for k, (a, b) in enumerate(zip(recorded, recomputed)):
            found = first_difference(a, b, f"{key}[{k}]")
            if found:
                return found
        return None
    same = type(recorded) is type(recomputed) or {type(recorded), type(recomputed)} <= {int, float}
    return None if same and recorded == recomputed else key


def verify_folder(folder: str | Path) -> tuple[Certificate, list[str]]:
    """Check an exported plan folder, then re-run its certificate from the task copy and the table.

    Returns the certificate and notes (every finding is a failure; a note says how many mesh triangles the
    clearance check read, for a robot with collision meshes).

    Raises:
        UsageError: the folder is not a plan folder (no plan.json).
        FolderRejected: a file is missing, altered or inconsistent with plan.json (exit 4).
    """
    folder = Path(folder)
    if not (folder / FILE).is_file():
        raise UsageError(f"{folder}: not a plan folder ({FILE} is missing)")
    try:
        content = read_manifest(folder)
    except (ValueError, UnicodeDecodeError) as exc:
        _fail(FILE, Gate.MANIFEST, "file", f"is not JSON ({exc})")
    declared, failures = read_declared(content)
    _reject(failures)
    assert declared is not None
    _reject(check_files(folder, declared) + check_unlisted(folder, declared))
    cell = load_cell(folder, declared)
    _reject(check_described(cell, content))
    values, failures = read_table(folder, declared)
    _reject(failures)
    assert values is not None
    tr = trajectory_of(declared, values)
    _reject(check_rows(cell, declared, content, tr))
    _reject(check_tip(cell, tr) + check_force(cell, tr))
    _reject(check_exports(folder, declared, values))
    try:
        certificate = certify(cell, tr)
    except CertificateUnsupported as exc:
        raise UsageError(str(exc)) from None
    if certificate.passed:
        key = first_difference(declared.certificate, certificate.as_dict())
        if key is not None:
            _fail(FILE, Gate.FIGURES, key, "differs from the recomputed certificate")
    triangles = mesh_triangles(cell.robot.geometry.geometryObjects)
    notes = (
        [f"the clearance check read the robot's collision meshes itself: {triangles} triangles"] if triangles else []
    )
    return certificate, notes
