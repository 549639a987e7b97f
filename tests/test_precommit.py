"""The pre-commit hook (.pre-commit-hooks.yaml) run by pre-commit itself on a repository with task files: it passes
on a good task file and fails on a bad one, with lint's diagnostic in its output.

The hook as other repositories use it (`repo:` a URL of tcmpc, `language: python`) makes pre-commit install tcmpc
and all its dependencies into an environment of its own: minutes, so that test runs only when asked for
(TCMPC_TEST_PRECOMMIT_INSTALL=1). The others run the same hook as `repo: local` with `language: system` and the
tcmpc of this environment (the second form in docs/integration.md); its id, entry and file filters are the ones
.pre-commit-hooks.yaml declares.
"""

from __future__ import annotations

import os
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from conftest import ROOT, TASKS

HOOKS = ROOT / ".pre-commit-hooks.yaml"


def _pre_commit(repo: Path, *args: str, home: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "PRE_COMMIT_HOME": str(home), "PRE_COMMIT_COLOR": "never"}
    env.pop("GITHUB_ACTIONS", None)  # lint's own format, not GitHub's annotations
    return subprocess.run(
        [sys.executable, "-m", "pre_commit", *args], cwd=repo, env=env, capture_output=True, text=True, timeout=1200
    )


def _git(repo: Path, *args: str) -> None:
    subprocess.run(["git", *args], cwd=repo, check=True, capture_output=True)


def test_the_hook_manifest_is_valid_for_pre_commit(tmp_path):
    done = _pre_commit(ROOT, "validate-manifest", str(HOOKS), home=tmp_path)
    assert done.returncode == 0, done.stdout + done.stderr
    [hook] = yaml.safe_load(HOOKS.read_text())
    assert hook["id"] == "tcmpc-lint" and hook["entry"] == "tcmpc lint" and hook["language"] == "python"
    assert hook["types"] == ["yaml"]


@pytest.fixture
def repository(tmp_path):
    """A git repository with a good task file and the tcmpc-lint hook as `repo: local`."""
    if shutil.which("git") is None:
        pytest.skip("pre-commit needs git")
    repo = tmp_path / "tasks-repo"
    repo.mkdir()
    _git(repo, "init", "-q")
    [hook] = yaml.safe_load(HOOKS.read_text())
    tcmpc = Path(sys.executable).with_name("tcmpc")
    assert hook["entry"].startswith("tcmpc ")
    local = {**hook, "language": "system", "entry": shlex.quote(str(tcmpc)) + hook["entry"][len("tcmpc") :]}
    config = {"repos": [{"repo": "local", "hooks": [local]}]}
    (repo / ".pre-commit-config.yaml").write_text(yaml.safe_dump(config, sort_keys=False))
    shutil.copyfile(TASKS / "good_minimal.yaml", repo / "good.yaml")
    # YAML that is not a task, in a dot-folder: the hook's default filter leaves it alone.
    (repo / ".github").mkdir()
    (repo / ".github" / "ci.yaml").write_text("on: push\njobs: {}\n")
    _git(repo, "add", "-A")
    return repo


@pytest.mark.slow
def test_hook_passes_on_a_good_task_file(repository, tmp_path):
    done = _pre_commit(repository, "run", "--all-files", home=tmp_path / "home")
    assert done.returncode == 0, done.stdout + done.stderr
    assert "tcmpc lint" in done.stdout and "Passed" in done.stdout


@pytest.mark.slow
def test_hook_fails_on_a_bad_task_file_with_the_diagnostic(repository, tmp_path):
    shutil.copyfile(TASKS / "bad" / "TC002_unknown_key.yaml", repository / "bad.yaml")
    _git(repository, "add", "bad.yaml")
    done = _pre_commit(repository, "run", "--all-files", home=tmp_path / "home")
    assert done.returncode == 1, done.stdout + done.stderr
    assert "Failed" in done.stdout
    assert "bad.yaml:8:3: TC002 [error] unknown key `q_inti` in `robot`" in done.stdout
    assert "did you mean `q_init`?" in done.stdout
    assert "good.yaml" not in done.stdout  # the good file has nothing to report


@pytest.mark.slow
@pytest.mark.skipif(
    os.environ.get("TCMPC_TEST_PRECOMMIT_INSTALL") != "1",
    reason="pre-commit installs tcmpc and its dependencies from PyPI (minutes); set TCMPC_TEST_PRECOMMIT_INSTALL=1",
)
def test_hook_as_other_repositories_use_it(repository, tmp_path):
    """`repo:` a clone of this repository at its HEAD, `language: python`: the first form in docs/integration.md."""
    hook_repo = tmp_path / "tcmpc"
    _git(tmp_path, "clone", "-q", str(ROOT), str(hook_repo))
    rev = subprocess.run(["git", "rev-parse", "HEAD"], cwd=hook_repo, capture_output=True, text=True, check=True)
    config = {"repos": [{"repo": str(hook_repo), "rev": rev.stdout.strip(), "hooks": [{"id": "tcmpc-lint"}]}]}
    (repository / ".pre-commit-config.yaml").write_text(yaml.safe_dump(config, sort_keys=False))
    _git(repository, "add", "-A")
    good = _pre_commit(repository, "run", "--files", "good.yaml", home=tmp_path / "home")
    assert good.returncode == 0 and "Passed" in good.stdout, good.stdout + good.stderr
    shutil.copyfile(TASKS / "bad" / "TC002_unknown_key.yaml", repository / "bad.yaml")
    _git(repository, "add", "bad.yaml")
    bad = _pre_commit(repository, "run", "--files", "bad.yaml", home=tmp_path / "home")
    assert bad.returncode == 1, bad.stdout + bad.stderr
    assert "bad.yaml:8:3: TC002 [error] unknown key `q_inti` in `robot`" in bad.stdout
