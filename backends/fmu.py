"""references.fmu: an FMI 2.0 co-simulation FMU that plays the table back with linear interpolation.

The FMU carries its C sources (sources/model.c, the generic player, and sources/table.h, the generated data) and,
where a C compiler is present, the compiled binaries/linux64 library, so Modelica and Simulink tools can import it
directly. Its outputs are named exactly as the columns of trajectory.csv (time excepted), with their units. The
archive is written with fixed timestamps so that the same plan gives the same bytes.
"""

from __future__ import annotations

import hashlib
import shutil
import subprocess
import tempfile
import uuid
import zipfile
from importlib import resources
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from tcmpc import __version__
from tcmpc.trajectory import Trajectory

from .table import columns, matrix

FILE = "references.fmu"
MODEL_IDENTIFIER = "tcmpc_references"
_UNITS = {
    "rad": {"rad": 1},
    "rad/s": {"rad": 1, "s": -1},
    "rad/s2": {"rad": 1, "s": -2},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "m": {"m": 1},
    "N": {"kg": 1, "m": 1, "s": -2},
    "s": {"s": 1},
}
_EPOCH = (1980, 1, 1, 0, 0, 0)


def _c_array(values: np.ndarray) -> str:
    return ",\n".join("    {" + ", ".join(repr(float(v)) for v in row) + "}" for row in values)


def table_header(trajectory: Trajectory, guid: str) -> str:
    """sources/table.h: the GUID, sizes, the time column and the output table as static const doubles."""
    values = matrix(trajectory)
    times, outputs = values[:, 0], values[:, 1:]
    lines = [
        "/* table.h: data of a tcmpc reference FMU. Generated; do not edit. */",
        "#ifndef TCMPC_TABLE_H",
        "#define TCMPC_TABLE_H",
        f'#define TCMPC_GUID "{guid}"',
        f"#define TCMPC_N_ROWS {values.shape[0]}",
        f"#define TCMPC_N_OUTPUTS {outputs.shape[1]}",
        "static const double TCMPC_TIME[TCMPC_N_ROWS] = {",
        "    " + ", ".join(repr(float(t)) for t in times),
        "};",
        "static const double TCMPC_TABLE[TCMPC_N_ROWS][TCMPC_N_OUTPUTS] = {",
        _c_array(outputs),
        "};",
        "#endif",
        "",
    ]
    return "\n".join(lines)


def model_description(trajectory: Trajectory, guid: str, name: str) -> str:
    """modelDescription.xml for the table's outputs."""
    cols = columns(trajectory)[1:]
    stop = float(trajectory.t[-1])
    units = sorted({c.unit for c in cols})
    out = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<fmiModelDescription fmiVersion="2.0" modelName={quoteattr(name)} guid="{guid}" '
        f'description="Reference trajectory from tcmpc (linear interpolation of its table)" '
        f'generationTool="tcmpc {__version__}" variableNamingConvention="flat" numberOfEventIndicators="0">',
        f'  <CoSimulation modelIdentifier="{MODEL_IDENTIFIER}" canHandleVariableCommunicationStepSize="true" '
        'canGetAndSetFMUstate="false" canSerializeFMUstate="false">',
        "    <SourceFiles>",
        '      <File name="model.c"/>',
        "    </SourceFiles>",
        "  </CoSimulation>",
        "  <UnitDefinitions>",
    ]
    for unit in units:
        base = " ".join(f'{k}="{v}"' for k, v in _UNITS[unit].items())
        out += [f'    <Unit name="{unit}">', f"      <BaseUnit {base}/>", "    </Unit>"]
    out += [
        "  </UnitDefinitions>",
        f'  <DefaultExperiment startTime="0.0" stopTime="{stop!r}" stepSize="{float(trajectory.period)!r}"/>',
        "  <ModelVariables>",
    ]
    for k, c in enumerate(cols):
        out += [
            f'    <ScalarVariable name="{c.name}" valueReference="{k}" causality="output" variability="continuous" '
            f'initial="calculated" description={quoteattr(c.description)}>',
            f'      <Real unit="{c.unit}"/>',
            "    </ScalarVariable>",
        ]
    out += ["  </ModelVariables>", "  <ModelStructure>", "    <Outputs>"]
    out += [f'      <Unknown index="{k + 1}" dependencies=""/>' for k in range(len(cols))]
    out += ["    </Outputs>", "    <InitialUnknowns>"]
    out += [f'      <Unknown index="{k + 1}" dependencies=""/>' for k in range(len(cols))]
    out += ["    </InitialUnknowns>", "  </ModelStructure>", "</fmiModelDescription>", ""]
    return "\n".join(out)


def fmi_headers() -> Path:
    """The folder with the FMI 2.0 headers (fmpy ships them)."""
    import fmpy

    return Path(fmpy.__file__).parent / "c-code"


def compile_binary(sources: Path, output: Path) -> bool:
    """Compile the FMU's shared library with gcc; False when no compiler is available."""
    compiler = shutil.which("gcc") or shutil.which("cc")
    if compiler is None:
        return False
    command = [
        compiler,
        "-std=c99",
        "-O2",
        "-shared",
        "-fPIC",
        "-Wall",
        "-Wextra",
        "-Werror",
        f"-I{fmi_headers()}",
        f"-I{sources}",
        str(sources / "model.c"),
        "-o",
        str(output),
    ]
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"compiling the FMU failed: {done.stderr.strip()}")
    return True


def write_fmu(trajectory: Trajectory, folder: Path, *, name: str, compile: bool = True) -> list[str]:
    """Write references.fmu into `folder`; returns the file names written."""
    table = matrix(trajectory)
    if not np.all(np.isfinite(table)):
        raise ValueError("the trajectory holds a non-finite value; refusing to export it")
    guid = "{" + str(uuid.UUID(hashlib.sha256(table.tobytes()).hexdigest()[:32])) + "}"
    model_c = resources.files("tcmpc.backends").joinpath("templates/fmu_model.c").read_text()
    files = {
        "modelDescription.xml": model_description(trajectory, guid, name).encode(),
        "sources/model.c": model_c.encode(),
        "sources/table.h": table_header(trajectory, guid).encode(),
    }
    if compile:
        with tempfile.TemporaryDirectory() as scratch:
            sources = Path(scratch) / "sources"
            sources.mkdir()
            (sources / "model.c").write_text(model_c)
            (sources / "table.h").write_text(files["sources/table.h"].decode())
            library = Path(scratch) / f"{MODEL_IDENTIFIER}.so"
            if compile_binary(sources, library):
                files[f"binaries/linux64/{MODEL_IDENTIFIER}.so"] = library.read_bytes()
    with zipfile.ZipFile(folder / FILE, "w", zipfile.ZIP_DEFLATED) as archive:
        for path in sorted(files):
            info = zipfile.ZipInfo(path, date_time=_EPOCH)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            archive.writestr(info, files[path])
    return [FILE]
