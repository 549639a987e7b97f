"""Builds of many tasks: folders and lists of task files, the process pool, the summary and the exit status."""

from __future__ import annotations

import hashlib
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tcmpc.batch import Job, Outcome, Status, collect_tasks, plan_jobs, summary, worst
from tcmpc.cli import ExitCode, cli
from tcmpc.errors import UsageError

EXAMPLES = Path(__file__).parent.parent / "examples"
CYCLIC = (EXAMPLES / "cyclic_circle.yaml").read_text()  # the quickest example to plan


def variant(folder: Path, name: str, seed: int = 0, file: str | None = None) -> Path:
    """The cyclic example under another name and planner seed, written to folder/<file or name>.yaml."""
    text = CYCLIC.replace("name: cyclic-circle", f"name: {name}").replace("  seed: 0", f"  seed: {seed}")
    path = folder / (file or f"{name}.yaml")
    path.write_text(text)
    return path


def hashes(folder: Path) -> dict[str, str]:
    """sha256 of every file under `folder`, by relative path."""
    return {
        p.relative_to(folder).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


def run_cli(*args: str):
    from click.testing import CliRunner

    return CliRunner().invoke(cli, list(args))


# --- collecting and naming tasks -----------------------------------------------------------------------------------


def test_a_folder_stands_for_its_task_files_only(tmp_path):
    variant(tmp_path, "b")
    variant(tmp_path, "a")
    (tmp_path / "ci.yaml").write_text("jobs: {}\n")  # YAML, but no `tcmpc:` key
    (tmp_path / "notes.txt").write_text("tcmpc: 1\n")
    (tmp_path / "sub").mkdir()
    variant(tmp_path / "sub", "deeper")
    assert [p.name for p in collect_tasks([tmp_path])] == ["a.yaml", "b.yaml"]


def test_a_file_named_twice_is_collected_once_and_a_named_file_needs_no_key(tmp_path):
    a = variant(tmp_path, "a")
    other = tmp_path / "other.yaml"
    other.write_text("name: x\n")
    assert collect_tasks([a, tmp_path, other]) == [a, other]


@pytest.mark.parametrize("make", ["missing", "empty"])
def test_a_missing_path_or_a_folder_without_tasks_is_a_usage_error(tmp_path, make):
    target = tmp_path / "tasks"
    if make == "empty":
        target.mkdir()
    with pytest.raises(UsageError, match="no task file" if make == "empty" else "no such file"):
        collect_tasks([target])


def test_two_tasks_of_one_name_are_refused_naming_both_files_before_anything_is_built(tmp_path):
    first = variant(tmp_path, "same", file="one.yaml")
    second = variant(tmp_path, "same", file="two.yaml")
    with pytest.raises(UsageError) as caught:
        plan_jobs([first, second], tmp_path / "plans")
    assert str(first) in str(caught.value) and str(second) in str(caught.value)
    result = run_cli("build", str(first), str(second), "-o", str(tmp_path / "plans"))
    assert result.exit_code == ExitCode.USAGE
    assert not (tmp_path / "plans").exists()


def test_each_task_goes_into_a_folder_of_its_name(tmp_path):
    jobs = plan_jobs([variant(tmp_path, "alpha", file="x.yaml"), variant(tmp_path, "beta")], tmp_path / "plans")
    assert [j.folder for j in jobs] == [tmp_path / "plans" / "alpha", tmp_path / "plans" / "beta"]


# --- status and summary --------------------------------------------------------------------------------------------


def test_the_batch_status_is_its_worst_task_status():
    job = Job(Path("t.yaml"), "t", Path("p/t"))
    ranked = [Status.OK, Status.LINT, Status.USAGE, Status.NO_PLAN, Status.CERTIFICATE, Status.INTERNAL]
    for k, status in enumerate(ranked):
        outcomes = [Outcome(job, s) for s in ranked[: k + 1]][::-1] + [Outcome(job, Status.CACHED)]
        assert worst(outcomes) is status
    assert worst([]) is Status.OK


def test_the_summary_has_a_row_per_task_with_its_figures():
    ok = Outcome(Job(Path("a.yaml"), "a", Path("p/a")), Status.OK, duration=2.0, time_optimal=1.6, stops=1)
    failed = Outcome(Job(Path("b.yaml"), "b", Path("p/b")), Status.NO_PLAN, "no path")
    lines = summary([ok, failed]).splitlines()
    assert lines[0].split()[:2] == ["task", "status"]
    assert lines[1].split()[:5] == ["a", "ok", "2.000", "1.250", "1"]
    assert lines[2].split()[:3] == ["b", "no", "plan"]
    assert "2 task(s)" in lines[-1]


# --- lint of folders -----------------------------------------------------------------------------------------------


def test_lint_takes_a_folder_and_checks_each_task_file_in_it(tmp_path):
    variant(tmp_path, "good")
    (tmp_path / "ci.yaml").write_text("jobs: [\n")  # not a task file: passed over, though it is not even YAML
    result = run_cli("lint", "--format", "concise", str(tmp_path))
    assert result.exit_code == ExitCode.OK, result.output
    bad = Path(__file__).parent / "tasks" / "bad" / "TC003_version.yaml"
    (tmp_path / "bad.yaml").write_text(bad.read_text())
    result = run_cli("lint", "--format", "concise", str(tmp_path))
    assert result.exit_code == ExitCode.LINT
    assert "bad.yaml" in result.output and "TC003" in result.output


# --- builds --------------------------------------------------------------------------------------------------------


def test_a_pool_starts_the_tasks_of_unknown_time_first_then_the_longest():
    from tcmpc.batch import longest_first

    jobs = [Job(Path(f"{n}.yaml"), n, Path(f"p/{n}")) for n in "abcde"]
    order = longest_first(jobs, {"a": 1.0, "c": 5.0, "d": 3.0})
    assert [j.name for j in order] == ["b", "e", "c", "d", "a"]


@pytest.mark.slow
def test_a_pool_writes_the_same_bytes_as_a_sequential_build_and_as_single_builds(tmp_path):
    tasks = tmp_path / "tasks"
    tasks.mkdir()
    variant(tasks, "c0", seed=0)
    variant(tasks, "c1", seed=1)
    sequential = run_cli("build", str(tasks), "-o", str(tmp_path / "seq"), "--jobs", "1", "--formats", "csv,c")
    assert sequential.exit_code == ExitCode.OK, sequential.output
    pooled = run_cli("build", str(tasks), "-o", str(tmp_path / "pool"), "--jobs", "2", "--formats", "csv,c")
    assert pooled.exit_code == ExitCode.OK, pooled.output
    for name in ("c0", "c1"):
        single = run_cli("build", str(tasks / f"{name}.yaml"), "-o", str(tmp_path / name), "--formats", "csv,c")
        assert single.exit_code == ExitCode.OK
        assert hashes(tmp_path / "seq" / name) == hashes(tmp_path / "pool" / name) == hashes(tmp_path / name)
    assert sorted(p.name for p in (tmp_path / "pool").iterdir()) == [".tcmpc-cache", "c0", "c1"]  # no staging folder


@pytest.mark.slow
def test_one_failing_task_does_not_stop_the_others_and_sets_the_exit_code(tmp_path):
    tasks = tmp_path / "tasks"
    tasks.mkdir()
    variant(tasks, "good")
    bad = Path(__file__).parent / "tasks" / "bad" / "TC303_unreachable.yaml"
    (tasks / "unreachable.yaml").write_text(bad.read_text())
    plans = tmp_path / "plans"
    plans.mkdir()
    (plans / "README.txt").write_text("the user's own file\n")
    result = run_cli("build", str(tasks), "-o", str(plans), "--jobs", "2", "--formats", "csv")
    assert result.exit_code == ExitCode.LINT, result.output
    assert (plans / "good" / "plan.json").is_file()
    assert (plans / "README.txt").read_text() == "the user's own file\n"
    rows = {line.split()[0]: line for line in result.output.splitlines()[-4:-1]}
    assert "lint errors" in rows[[n for n in rows if n != "good" and n != "task"][0]]


@pytest.mark.slow
@pytest.mark.parametrize("portfolio", [(), ("--seeds", "0-1")])
def test_ctrl_c_stops_the_workers_and_leaves_no_partial_folder(tmp_path, portfolio):
    tasks = tmp_path / "tasks"
    tasks.mkdir()
    variant(tasks, "c0", seed=0)
    variant(tasks, "c1", seed=1)
    plans = tmp_path / "plans"
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    command = [sys.executable, "-m", "tcmpc", "build", str(tasks), "-o", str(plans), "--jobs", "2", *portfolio]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    deadline = time.monotonic() + 120
    while not any(plans.glob(".*.tmp-*")) and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)  # wait until a worker is writing a folder: the worst moment to be stopped
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=120)
    if process.returncode == ExitCode.OK:
        pytest.skip("the build ended before it could be interrupted")
    assert process.returncode == ExitCode.INTERRUPTED, err
    left = sorted(p.name for p in plans.iterdir()) if plans.exists() else []
    assert not [name for name in left if name.startswith(".")]
    for name in left:  # a folder there is a whole plan: every file its plan.json lists
        import json

        listed = json.loads((plans / name / "plan.json").read_text())["files"]
        assert all(hashes(plans / name).get(f) == entry["sha256"] for f, entry in listed.items())


@pytest.mark.slow
def test_a_local_worker_killed_mid_build_fails_only_its_task(tmp_path):
    import multiprocessing
    import threading

    from tcmpc.batch import Options, plan_jobs, run

    tasks = tmp_path / "tasks"
    tasks.mkdir()
    jobs = plan_jobs([variant(tasks, f"c{k}", seed=k) for k in range(3)], tmp_path / "plans")
    outcomes: list = []
    thread = threading.Thread(target=lambda: outcomes.extend(run(jobs, Options(formats=("csv",)), 2)))
    thread.start()
    deadline = time.monotonic() + 120
    while not any((tmp_path / "plans").glob(".*.tmp-*")) and time.monotonic() < deadline:
        time.sleep(0.05)  # a worker is writing a folder
    workers = multiprocessing.active_children()
    assert workers
    workers[0].kill()
    thread.join(timeout=600)
    assert not thread.is_alive()
    failed = [o for o in outcomes if o.status is not Status.OK]
    assert len(failed) == 1, [o.message for o in outcomes]
    assert "killed (SIGKILL)" in failed[0].message
    for o in outcomes:  # a finished task has its whole folder, the killed one none, and nothing half-written is left
        assert (o.job.folder / "plan.json").is_file() == (o.status is Status.OK)
    assert not list((tmp_path / "plans").glob(".*.tmp-*"))


def test_a_pool_tells_a_dead_workers_item_and_runs_the_rest_on_a_new_worker():
    from poolitems import exit_on_negative

    from tcmpc.pool import WorkerDied, run_pool

    told: dict[int, object] = {}
    run_pool([1, -9, 2, 3], 2, exit_on_negative, lambda k, result: told.__setitem__(k, result))
    assert told[0] == 1 and told[2] == 2 and told[3] == 3
    assert told[1] == WorkerDied(-9) and "SIGKILL" in str(told[1])


# --- the cache -----------------------------------------------------------------------------------------------------


def fake_plan(folder: Path) -> None:
    """A folder shaped as a plan folder: plan.json listing a file with its sha256, and the task copy."""
    import json

    folder.mkdir(parents=True)
    (folder / "trajectory.csv").write_text("t\n0\n")
    (folder / "task.yaml").write_text(CYCLIC)
    digest = hashlib.sha256((folder / "trajectory.csv").read_bytes()).hexdigest()
    task_digest = hashlib.sha256((folder / "task.yaml").read_bytes()).hexdigest()
    content = {"files": {"trajectory.csv": {"sha256": digest}}, "task": {"file": "task.yaml", "sha256": task_digest}}
    (folder / "plan.json").write_text(json.dumps(content))


def test_the_cache_key_changes_with_the_task_the_options_and_the_robot_file(tmp_path):
    from tcmpc import cache
    from tcmpc.batch import Options

    task = variant(tmp_path, "c")
    key = cache.build_key(task, Options())
    assert key is not None and key == cache.build_key(task, Options(force=True))
    assert key != cache.build_key(task, Options(seed=3))
    assert key != cache.build_key(task, Options(formats=("csv",)))
    task.write_text(task.read_text() + "\n")
    assert key != cache.build_key(task, Options())
    urdf = (Path(__file__).parent.parent / "compiler" / "model" / "robots" / "kuka_lwr4.urdf").read_text()
    (tmp_path / "arm.urdf").write_text(urdf)
    task.write_text(task.read_text().replace("model: kuka_lwr4", "urdf: arm.urdf"))
    with_file = cache.build_key(task, Options())
    (tmp_path / "arm.urdf").write_text(urdf + "<!-- changed -->\n")
    assert with_file is not None and with_file != cache.build_key(task, Options())
    (tmp_path / "arm.urdf").unlink()
    assert cache.build_key(task, Options()) is None  # the build will say the file is missing


def test_the_cache_never_serves_a_changed_or_deleted_folder(tmp_path):
    from tcmpc import cache

    out = tmp_path / "plans"
    fake_plan(out / "c")
    entries: dict = {}
    cache.record(entries, "c", "k", out / "c", seconds=12.3456)
    cache.write(out, entries)
    entries = cache.read(out)
    assert cache.is_fresh(entries, "c", "k", out / "c")
    assert cache.cpu_times(entries) == {"c": 12.346}  # [s], what the next batch orders its builds by
    assert not cache.is_fresh(entries, "c", "other key", out / "c")
    assert not cache.is_fresh(entries, "d", "k", out / "d")
    (out / "c" / "trajectory.csv").write_text("t\n1\n")
    assert not cache.is_fresh(entries, "c", "k", out / "c")
    (out / "c" / "trajectory.csv").unlink()
    assert not cache.is_fresh(entries, "c", "k", out / "c")
    (out / cache.FILE).write_text("{not json")
    assert cache.read(out) == {}


@pytest.mark.slow
def test_a_second_build_rebuilds_only_the_tasks_that_changed(tmp_path):
    tasks = tmp_path / "tasks"
    tasks.mkdir()
    variant(tasks, "c0", seed=0)
    variant(tasks, "c1", seed=1)
    plans = tmp_path / "plans"
    args = ("build", str(tasks), "-o", str(plans), "--jobs", "2", "--formats", "csv")
    first = run_cli(*args)
    assert first.exit_code == ExitCode.OK, first.output
    written = {name: (plans / name / "plan.json").stat().st_mtime_ns for name in ("c0", "c1")}
    again = run_cli(*args)
    assert again.exit_code == ExitCode.OK
    assert "c0: cached" in again.output and "c1: cached" in again.output
    assert {name: (plans / name / "plan.json").stat().st_mtime_ns for name in written} == written
    (tasks / "c1.yaml").write_text((tasks / "c1.yaml").read_text() + "# touched\n")
    third = run_cli(*args)
    assert "c0: cached" in third.output and "c1: ok" in third.output
    assert (plans / "c0" / "plan.json").stat().st_mtime_ns == written["c0"]
    (plans / "c0" / "trajectory.csv").write_text("edited by hand\n")
    fourth = run_cli(*args)
    assert "c0: ok" in fourth.output and "c1: cached" in fourth.output
    assert "c0: ok" in run_cli(*args, "--no-cache").output


# --- a Dask cluster ------------------------------------------------------------------------------------------------


@pytest.mark.slow
def test_a_dask_cluster_writes_the_same_folders_as_a_local_build(tmp_path):
    distributed = pytest.importorskip("distributed")
    tasks = tmp_path / "tasks"
    tasks.mkdir()
    for k in range(2):
        variant(tasks, f"c{k}", seed=k)
    urdf = (Path(__file__).parent.parent / "compiler" / "model" / "robots" / "kuka_lwr4.urdf").read_text()
    (tmp_path / "robots").mkdir()
    (tmp_path / "robots" / "arm.urdf").write_text(urdf)  # travels with its task, `..` and all
    own_robot = variant(tasks, "c-urdf", seed=2)
    own_robot.write_text(own_robot.read_text().replace("model: kuka_lwr4", "urdf: ../robots/arm.urdf"))
    local = run_cli("build", str(tasks), "-o", str(tmp_path / "local"), "--jobs", "1", "--formats", "csv,c")
    assert local.exit_code == ExitCode.OK, local.output
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as lc:
        remote = run_cli(
            "build",
            str(tasks),
            "-o",
            str(tmp_path / "remote"),
            "--scheduler",
            lc.scheduler_address,
            "--formats",
            "csv,c",
        )
    assert remote.exit_code == ExitCode.OK, remote.output
    for name in ("c0", "c1", "c-urdf"):
        assert hashes(tmp_path / "remote" / name) == hashes(tmp_path / "local" / name)
    assert "robot/arm.urdf" in hashes(tmp_path / "remote" / "c-urdf")
    assert sorted(p.name for p in (tmp_path / "remote").iterdir()) == [".tcmpc-cache", "c-urdf", "c0", "c1"]


def test_an_unreachable_scheduler_is_a_usage_error(tmp_path):
    pytest.importorskip("distributed")
    result = run_cli(
        "build",
        str(variant(tmp_path, "a")),
        str(variant(tmp_path, "b")),
        "-o",
        str(tmp_path / "p"),
        "--scheduler",
        "tcp://127.0.0.1:9",
    )
    assert result.exit_code == ExitCode.USAGE, result.output
    assert "Dask scheduler" in result.output


@pytest.mark.slow
def test_a_worker_killed_mid_build_fails_its_task_and_the_others_finish(tmp_path):
    import threading

    import dask

    distributed = pytest.importorskip("distributed")
    from tcmpc.batch import Options, plan_jobs
    from tcmpc.cluster import run_on_cluster

    tasks = tmp_path / "tasks"
    tasks.mkdir()
    jobs = plan_jobs([variant(tasks, f"c{k}", seed=k) for k in range(3)], tmp_path / "plans")
    outcomes: list = []
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):  # no rerun elsewhere: the task fails
        with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as lc:
            address = lc.scheduler_address
            thread = threading.Thread(
                target=lambda: outcomes.extend(run_on_cluster(address, jobs, Options(formats=("csv",)), lambda _: None))
            )
            thread.start()
            with distributed.Client(address) as client:
                deadline = time.monotonic() + 120
                busy = None
                while busy is None and time.monotonic() < deadline:
                    busy = next((w for w, keys in client.processing().items() if keys), None)
                    time.sleep(0.2)
                assert busy is not None
                time.sleep(1.0)  # the build is under way on that worker
                nanny = next(n for n in lc.workers.values() if n.worker_address == busy)
                nanny.process.process.kill()
            thread.join(timeout=600)
    assert not thread.is_alive()
    failed = [o for o in outcomes if o.status is not Status.OK]
    assert failed and len(failed) < len(jobs)
    assert all("KilledWorker" in o.message for o in failed)
    for o in outcomes:  # a finished task has its whole folder, a failed one none
        assert (o.job.folder / "plan.json").is_file() == (o.status is Status.OK)
    assert not list((tmp_path / "plans").glob(".*.tmp-*"))


# --- seed portfolios -----------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "seeds"),
    [("0-7", tuple(range(8))), ("0,3,5", (0, 3, 5)), ("5, 0-2 ,1", (0, 1, 2, 5)), ("4", (4,)), ("3-3", (3,))],
)
def test_seeds_are_a_range_a_list_or_both(text, seeds):
    from tcmpc.portfolio import describe_seeds, parse_seeds

    assert parse_seeds(text) == seeds
    assert parse_seeds(describe_seeds(seeds)) == seeds


@pytest.mark.parametrize(
    ("text", "fix"),
    [
        ("7-0", "write it 0-7"),
        ("0..7", "e.g. --seeds 0-7, --seeds 0,3,5"),
        ("", "e.g. --seeds 0-7"),
        ("0,,3", "e.g. --seeds 0-7"),
        ("-1", "e.g. --seeds 0-7"),
        ("a-b", "e.g. --seeds 0-7"),
        ("0-99999999999", "out of range"),
    ],
)
def test_a_malformed_seed_list_is_a_usage_error_that_names_the_fix(tmp_path, text, fix):
    from tcmpc.portfolio import parse_seeds

    with pytest.raises(UsageError, match=re.escape(fix)):
        parse_seeds(text)
    result = run_cli("build", str(variant(tmp_path, "a")), "-o", str(tmp_path / "p"), "--seeds", text)
    assert result.exit_code == ExitCode.USAGE
    assert "--seeds" in result.output and fix in result.output
    assert not (tmp_path / "p").exists()


def test_seed_and_seeds_together_are_a_usage_error(tmp_path):
    result = run_cli("build", str(variant(tmp_path, "a")), "-o", str(tmp_path / "p"), "--seed", "1", "--seeds", "0-3")
    assert result.exit_code == ExitCode.USAGE
    assert "--seed" in result.output and "--seeds" in result.output


def seed_result(seed, stops=None, duration=None, status="ok"):
    from tcmpc.portfolio import SeedResult

    return SeedResult(seed, status == "ok", status, duration, None, stops, None, "" if status == "ok" else "failed")


def by_criterion(results):
    """The seed the stated criterion keeps, computed here from its words: fewest stops, shortest, lowest seed."""
    built = [r for r in results if r.ok]
    fewest = min(r.stops for r in built)
    shortest = min(r.duration for r in built if r.stops == fewest)
    return min(r.seed for r in built if r.stops == fewest and r.duration == shortest)


@pytest.mark.parametrize(
    "results",
    [
        [seed_result(0, 2, 0.5), seed_result(1, 1, 0.9), seed_result(2, 3, 0.4)],  # fewer stops beat a shorter plan
        [seed_result(0, 1, 0.9), seed_result(1, 1, 0.6), seed_result(2, 1, 0.7)],  # then the shorter plan
        [seed_result(4, 1, 0.6), seed_result(2, 1, 0.6), seed_result(3, 2, 0.1)],  # then the lowest seed
        [seed_result(0, status="no plan"), seed_result(1, 5, 2.0), seed_result(2, status="certificate failed")],
    ],
)
def test_the_kept_seed_is_the_best_by_the_criterion_whatever_order_the_seeds_ended_in(results):
    import itertools

    from tcmpc.portfolio import choose, record

    expected = by_criterion(results)
    for order in itertools.permutations(results):
        choice = choose(order)
        assert choice.kept == expected
        assert f"seed {expected}" in choice.why
        assert record(order, choice) == record(results, choose(results))
    entries = record(results, choose(results))["seeds"]
    assert [e["seed"] for e in entries] == sorted(r.seed for r in results)
    assert all(("stops_added" in e) == (e["status"] == "ok") for e in entries)


def test_no_seed_with_a_plan_keeps_none_and_the_task_fails_with_its_least_severe_failure():
    from tcmpc.batch import Options, settle
    from tcmpc.portfolio import choose

    assert choose([seed_result(0, status="no plan"), seed_result(1, status="no plan")]).kept is None
    job = Job(Path("t.yaml"), "t", Path("p/t"))
    failed = {
        0: Outcome(job, Status.CERTIFICATE, "certificate failed"),
        1: Outcome(job, Status.NO_PLAN, "no plan for subproblem 1"),
        2: Outcome(job, Status.NO_PLAN, "no plan for subproblem 2"),
    }

    def install(seed, record):
        raise AssertionError("nothing is installed")

    outcome = settle(job, Options(seeds=(0, 1, 2)), failed, install)
    assert outcome.status is Status.NO_PLAN
    assert "no seed of 0-2 gave a plan" in outcome.message and "seed 1: no plan for subproblem 1" in outcome.message


@pytest.mark.slow
def test_a_portfolio_keeps_the_best_seed_whose_folder_is_that_seeds_single_build_but_for_the_record(tmp_path):
    import json

    from tcmpc.batch import Options, build_job

    seeds = (0, 1, 2)
    tasks = tmp_path / "tasks"
    tasks.mkdir()
    task = variant(tasks, "c")
    singles = {
        k: build_job(Job(task, "c", tmp_path / f"seed{k}"), Options(seed=k, formats=("csv", "c"))) for k in seeds
    }
    assert all(o.status is Status.OK for o in singles.values())
    best = min(seeds, key=lambda k: (singles[k].stops, singles[k].duration, k))
    plans = tmp_path / "plans"
    result = run_cli("build", str(tasks), "-o", str(plans), "--seeds", "0-2", "--jobs", "2", "--formats", "csv,c")
    assert result.exit_code == ExitCode.OK, result.output
    assert sorted(p.name for p in plans.iterdir()) == [".tcmpc-cache", "c"]  # no staging folder left
    kept, single = hashes(plans / "c"), hashes(tmp_path / f"seed{best}")
    assert {f: h for f, h in kept.items() if f != "plan.json"} == {f: h for f, h in single.items() if f != "plan.json"}
    content = json.loads((plans / "c" / "plan.json").read_text())
    record = content.pop("portfolio")
    assert (json.dumps(content, indent=2) + "\n").encode() == (tmp_path / f"seed{best}" / "plan.json").read_bytes()
    assert record["kept"] == best and content["seed"] == best
    assert [e["seed"] for e in record["seeds"]] == list(seeds)
    for entry in record["seeds"]:
        assert (entry["stops_added"], entry["duration"]) == (
            singles[entry["seed"]].stops,
            singles[entry["seed"]].duration,
        )
    assert "planning_time" not in record["seeds"][0]
    again = run_cli("build", str(tasks), "-o", str(plans), "--seeds", "0-2", "--formats", "csv,c")
    assert "c: cached" in again.output


@pytest.mark.slow
def test_a_portfolio_on_a_dask_cluster_keeps_the_same_seed_and_bytes_as_on_the_pool(tmp_path):
    distributed = pytest.importorskip("distributed")
    tasks = tmp_path / "tasks"
    tasks.mkdir()
    variant(tasks, "c")
    args = ("build", str(tasks), "--seeds", "1,2", "--formats", "csv")
    pooled = run_cli(*args, "-o", str(tmp_path / "pool"), "--jobs", "2")
    assert pooled.exit_code == ExitCode.OK, pooled.output
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as lc:
        remote = run_cli(*args, "-o", str(tmp_path / "remote"), "--scheduler", lc.scheduler_address)
    assert remote.exit_code == ExitCode.OK, remote.output
    assert hashes(tmp_path / "remote" / "c") == hashes(tmp_path / "pool" / "c")
    assert sorted(p.name for p in (tmp_path / "remote").iterdir()) == [".tcmpc-cache", "c"]
