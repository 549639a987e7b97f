"""The build cache of a folder of plans: which plan folders are up to date, so a batch build need not rebuild them.

`DIR/.tcmpc-cache` is a JSON object with one entry per task name: the sha256 of what the build depended on (the
task file's bytes, the options, the robot's URDF, the tcmpc version), the sha256 of the plan.json it wrote and the CPU
time the build took (the next batch starts its longest builds first). A task is up to date when both sha256 still
hold and every file plan.json lists still has its sha256: a plan folder that was changed or deleted since is never
served.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
from dataclasses import asdict
from pathlib import Path
from typing import Any

from tcmpc import __version__
from tcmpc.manifest import FILE as MANIFEST

FILE = ".tcmpc-cache"
#: The cache file's own format; a file of another is ignored (every task is built and the file rewritten).
FORMAT = 1


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def build_key(task: Path, options: Any) -> str | None:
    """sha256 of everything a task's build depends on, or None when it cannot be told (the build then runs and
    says what is wrong). `options` is a dataclass of build options (`force` is left out: it changes what may be
    replaced, not what is built)."""
    from tcmpc.model.meshes import self_contained_urdf
    from tcmpc.model.robot import resolve_model
    from tcmpc.task.loader import load_task

    try:
        loaded, _ = load_task(task)
        if loaded is None:
            return None
        files = resolve_model(loaded.robot, task.parent)
        _, meshes = self_contained_urdf(files.urdf, files.package_dirs)
        depends = {
            "tcmpc": __version__,
            "task": _sha256(task),
            "urdf": _sha256(files.urdf),
            "srdf": _sha256(files.srdf) if files.srdf is not None else None,
            "meshes": {name: _sha256(path) for name, path in meshes.items()},
            "options": {k: v for k, v in asdict(options).items() if k != "force"},
        }
    except Exception:  # an unreadable file or robot: no key, so no cache; the build tells the user
        return None
    return hashlib.sha256(json.dumps(depends, sort_keys=True, default=list).encode()).hexdigest()


def plan_fingerprint(folder: Path) -> str | None:
    """sha256 of the folder's plan.json if every file it lists still has the sha256 it lists; else None."""
    try:
        content = json.loads((folder / MANIFEST).read_text(encoding="utf-8"))
        files = content["files"]
        for name, entry in files.items():
            if _sha256(folder / name) != entry["sha256"]:
                return None
        if _sha256(folder / content["task"]["file"]) != content["task"]["sha256"]:
            return None
        return _sha256(folder / MANIFEST)
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return None


Entries = dict[str, dict[str, Any]]


def read(out: Path) -> Entries:
    """The entries of `out/.tcmpc-cache` by task name (none if it is missing, unreadable or of another format)."""
    try:
        content = json.loads((out / FILE).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    if not isinstance(content, dict) or content.get("format") != FORMAT or not isinstance(content.get("tasks"), dict):
        return {}
    return content["tasks"]


def is_fresh(entries: Entries, name: str, key: str | None, folder: Path) -> bool:
    """Whether task `name`'s plan folder is up to date: same key as its last successful build, folder unchanged."""
    entry = entries.get(name)
    if key is None or not isinstance(entry, dict) or entry.get("key") != key:
        return False
    return plan_fingerprint(folder) == entry.get("plan")


def record(entries: Entries, name: str, key: str | None, folder: Path, seconds: float | None = None) -> None:
    """Note task `name`'s successful build (`key` as computed before it ran; `seconds` [s] of CPU it took)."""
    fingerprint = plan_fingerprint(folder)
    if key is None or fingerprint is None:
        entries.pop(name, None)
    else:
        entries[name] = {"key": key, "plan": fingerprint}
        if seconds is not None:
            entries[name]["cpu_seconds"] = round(seconds, 3)


def cpu_times(entries: Entries) -> dict[str, float]:
    """The CPU time each task's last recorded build took [s] (a task the cache knows no time of is left out)."""
    return {
        name: float(entry["cpu_seconds"])
        for name, entry in entries.items()
        if isinstance(entry, dict) and isinstance(entry.get("cpu_seconds"), int | float)
    }


def write(out: Path, entries: Entries) -> None:
    """Write `out/.tcmpc-cache` whole (a temporary file moved into place); a folder that cannot take it is left."""
    temporary = out / f"{FILE}.tmp-{os.getpid()}"
    text = json.dumps({"format": FORMAT, "tcmpc": __version__, "tasks": dict(sorted(entries.items()))}, indent=1)
    try:
        out.mkdir(parents=True, exist_ok=True)
        temporary.write_text(text + "\n", encoding="utf-8")
        os.replace(temporary, out / FILE)
    except OSError:
        with contextlib.suppress(OSError):
            temporary.unlink()
