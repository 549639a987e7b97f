"""The plots drawn by a child process: the same files as in process, a fallback when the child fails or a fork is not
safe, and nothing left behind."""

from __future__ import annotations

import threading

import pytest

from tcmpc.backends import plot_worker
from tcmpc.backends.plots import write_plots


@pytest.mark.slow
def test_the_child_writes_the_files_an_in_process_drawing_writes(built_smooth, tmp_path):
    result, folder = built_smooth
    target = tmp_path / "plan"
    job = plot_worker.start_plots(result.trajectory, result.cell, target)
    assert job is not None
    scratch = job.folder
    assert scratch.parent == tmp_path
    (tmp_path / "out").mkdir()
    written = job.collect(result.trajectory, tmp_path / "out", result.cell)
    (tmp_path / "here").mkdir()
    in_process = write_plots(result.trajectory, tmp_path / "here", result.cell)
    assert written == in_process
    for name in written:
        assert (tmp_path / "out" / name).read_bytes() == (tmp_path / "here" / name).read_bytes(), name
        assert (tmp_path / "out" / name).read_bytes() == (folder / name).read_bytes(), name
    assert not scratch.exists() and not target.exists()


@pytest.mark.slow
def test_a_failing_child_leaves_the_plots_to_the_parent(built_smooth, tmp_path, monkeypatch):
    result, _ = built_smooth

    def broken(*_args):
        raise RuntimeError("no plots in the child")

    monkeypatch.setattr(plot_worker, "write_plots", broken)
    job = plot_worker.start_plots(result.trajectory, result.cell, tmp_path / "plan")
    assert job is not None
    job.process.join()
    assert job.process.exitcode == 1
    monkeypatch.undo()  # the parent draws with the real function
    (tmp_path / "out").mkdir()
    written = job.collect(result.trajectory, tmp_path / "out", result.cell)
    assert written and all((tmp_path / "out" / name).stat().st_size > 5000 for name in written)
    assert not job.folder.exists()


@pytest.mark.slow
def test_a_cancelled_child_is_stopped_and_its_folder_removed(built_smooth, tmp_path):
    result, _ = built_smooth
    job = plot_worker.start_plots(result.trajectory, result.cell, tmp_path / "plan")
    assert job is not None
    job.cancel()
    assert not job.process.is_alive()
    assert list(tmp_path.iterdir()) == []


def test_no_child_is_forked_while_other_threads_run(tmp_path):
    release = threading.Event()
    other = threading.Thread(target=release.wait)
    other.start()
    try:
        assert plot_worker.start_plots(None, None, tmp_path / "plan") is None  # type: ignore[arg-type]
    finally:
        release.set()
        other.join()
    assert list(tmp_path.iterdir()) == []
