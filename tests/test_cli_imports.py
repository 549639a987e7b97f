"""The command line imports what a command needs: `tcmpc lint` leaves the planner's, the time law's and the
exporters' heavy dependencies alone (a lint is run on every save of a task file, and they take seconds to import)."""

from __future__ import annotations

import json
import subprocess
import sys

from conftest import EXAMPLES

#: Modules `tcmpc lint` must not import: plotting, the optimal-control and time-law solvers, the FMU tools, the
#: simulator, the certificate's geometry library, the spline interpolation of scipy, and the later stages of tcmpc
#: itself (planner, time law, certificate, exports; the batch builds' process pools, for files named one by one).
NOT_FOR_LINT = (
    *("matplotlib", "casadi", "fmpy", "toppra", "ruckig", "mujoco", "fcl", "trimesh", "scipy.interpolate"),
    *("tcmpc.plan", "tcmpc.timelaw", "tcmpc.verify", "tcmpc.backends", "tcmpc.batch", "multiprocessing"),
)

_PROBE = """
import json, sys
from tcmpc.cli import main
try:
    main(sys.argv[1:])
except SystemExit as exc:
    code = exc.code
print(json.dumps({"code": code, "modules": sorted(sys.modules)}))
"""


def _imported_by(*args: str) -> tuple[int, set[str]]:
    done = subprocess.run(
        [sys.executable, "-c", _PROBE, *args], capture_output=True, text=True, timeout=120, check=False
    )
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout.strip().splitlines()[-1])
    return report["code"], set(report["modules"])


def test_lint_of_every_example_with_explain_imports_none_of_the_heavy_dependencies():
    code, modules = _imported_by("lint", "--explain", *map(str, sorted(EXAMPLES.glob("*.yaml"))))
    assert code == 0
    loaded = sorted(m for m in NOT_FOR_LINT if m in modules)
    assert not loaded, f"tcmpc lint imported {loaded}"
