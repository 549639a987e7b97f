"""The plots drawn by a child process while the build certifies the trajectory and writes the other files.

Drawing the figures is the longest export (matplotlib: about 2 s of CPU for the nine figures of a whiteboard plan)
and needs nothing the certificate computes, so a build forks a child that draws them into a folder of its own
beside the plan as soon as the trajectory is joined; the plan folder takes them over when it is written. The child
runs `write_plots` on the same data, so its files are the bytes an in-process drawing writes. On a machine with a
free core the plots then cost the build no wall-clock time beyond what the certificate and the other exports take.

The plots are drawn in process at export instead (as before) where a fork is not safe or not possible: in a
daemonic process (a multiprocessing pool's worker may not have children), in a process running other threads (a
fork copies their locks in whatever state they are), on a platform without fork; and when the child fails, so that
its error shows as it would have.
"""

from __future__ import annotations

import multiprocessing
import os
import shutil
import sys
import threading
from pathlib import Path

from tcmpc.model.workcell import Workcell
from tcmpc.trajectory import Trajectory

from .plots import FOLDER, write_plots

#: The child's list of the files it wrote, one per line, beside its plots folder.
_WRITTEN = "written.txt"


def _draw(trajectory: Trajectory, cell: Workcell, folder: Path) -> None:
    """The child: draw every plot into folder/plots, then list them; any failure only sets the exit status (the
    parent draws the plots itself then, and reports the error as an in-process drawing would)."""
    try:
        written = write_plots(trajectory, folder, cell)
        (folder / _WRITTEN).write_text("\n".join(written), encoding="utf-8")
    except BaseException:
        os._exit(1)


class PlotJob:
    """The plots of one trajectory, drawn by a child process into `folder` (a scratch folder beside the plan)."""

    def __init__(self, process: multiprocessing.process.BaseProcess, folder: Path) -> None:
        self.process = process
        self.folder = folder

    def collect(self, trajectory: Trajectory, folder: Path, cell: Workcell) -> list[str]:
        """Wait for the child and move its plots into folder/plots (drawing them here if it failed); returns the file
        names written, relative to `folder`, as `write_plots` does."""
        self.process.join()
        listing = self.folder / _WRITTEN
        if self.process.exitcode != 0 or not listing.exists():
            self.cancel()
            return write_plots(trajectory, folder, cell)
        written = listing.read_text(encoding="utf-8").splitlines()
        os.replace(self.folder / FOLDER, folder / FOLDER)
        self.cancel()
        return written

    def cancel(self) -> None:
        """Stop the child if it still runs and remove its folder (after `collect`, only the folder is left)."""
        if self.process.is_alive():
            self.process.terminate()
        self.process.join()
        shutil.rmtree(self.folder, ignore_errors=True)


def start_plots(trajectory: Trajectory, cell: Workcell, beside: Path) -> PlotJob | None:
    """Fork a child that draws the plots of `trajectory` into a scratch folder next to `beside` (the plan folder to
    be written, so that its plots move in by a rename); None where the plots must be drawn in process."""
    if (
        "fork" not in multiprocessing.get_all_start_methods()
        or multiprocessing.current_process().daemon
        or threading.active_count() > 1
    ):
        return None
    folder = beside.parent / f".{beside.name}.plots-{os.getpid()}"
    try:
        shutil.rmtree(folder, ignore_errors=True)
        folder.mkdir(parents=True)
    except OSError:
        return None
    # The child would write out whatever the parent's buffers hold as well.
    sys.stdout.flush()
    sys.stderr.flush()
    process = multiprocessing.get_context("fork").Process(target=_draw, args=(trajectory, cell, folder), daemon=True)
    process.start()
    return PlotJob(process, folder)
