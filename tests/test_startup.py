"""Start-up: each command imports what it uses, when it uses it (docs/performance.md).

Not timed (the start-up times are `fcctl bench`'s figures): a fresh interpreter runs one
command through `fcctl.cli` and reports the modules it loaded, and the heavy ones the command
does not use must be absent. Each fails when an eager import comes back.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

#: Never needed to show help, validate a config or simulate and log a run.
PLOTS_AND_STUDIES = (
    "matplotlib",
    "dask",
    "pyarrow",
    "pandas",
    "fcctl.plots",
    "fcctl.sweeps",
    "fcctl.comparisons",
)


def loaded_by(args: list[str], cwd: Path) -> set[str]:
    """The modules a fresh interpreter holds after running `fcctl ARGS` (which must succeed)."""
    code = (
        "import json, sys\n"
        "from fcctl.cli import app\n"
        "try:\n"
        f"    app({args!r})\n"
        "except SystemExit as exc:\n"
        "    assert not exc.code, exc.code\n"
        "print(json.dumps(sorted(sys.modules)), file=sys.stderr)\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=cwd, check=False
    )
    assert done.returncode == 0, done.stderr
    return set(json.loads(done.stderr.strip().splitlines()[-1]))


def present(modules: set[str], names: tuple[str, ...]) -> list[str]:
    """Which of the packages `names` (or their submodules) are in `modules`."""
    return [n for n in names if any(m == n or m.startswith(n + ".") for m in modules)]


def test_help_loads_neither_numpy_nor_pydantic_nor_the_config(tmp_path: Path) -> None:
    modules = loaded_by(["--help"], tmp_path)
    assert present(modules, ("numpy", "pydantic", "fcctl.config", *PLOTS_AND_STUDIES)) == []


def test_validate_loads_the_config_path_only(tmp_path: Path) -> None:
    """No scipy (the §2.2 regularity check factorises in Python), no Pinocchio, no rosbags,
    nothing of the simulation or the logs."""
    modules = loaded_by(["validate"], tmp_path)
    assert "fcctl.config" in modules  # it did validate
    heavy = ("scipy", "pinocchio", "rosbags", "numpy.f2py", "pydoc", *PLOTS_AND_STUDIES)
    assert present(modules, heavy) == []
    above = ("fcctl.model", "fcctl.control", "fcctl.plant", "fcctl.experiment", "fcctl.logs")
    assert present(modules, above) == []


@pytest.mark.parametrize("stage", [None, "4.4"])
def test_simulate_loads_neither_scipy_linalg_nor_the_log_reader(tmp_path: Path, stage) -> None:
    """dgesv comes from scipy's extension module alone (fcctl.linalg); the impedance
    adaptation, the only user of scipy.linalg, is off; writing logs needs no reader."""
    args = ["simulate", "--out", str(tmp_path / "run")]
    modules = loaded_by([*args, "--stage", stage] if stage else args, tmp_path)
    assert "fcctl.logs.writer" in modules and "scipy.linalg._flapack" in modules
    heavy = ("scipy.linalg.lapack", "numpy.f2py", "numpy.ma", "pydoc", *PLOTS_AND_STUDIES)
    assert present(modules, heavy) == []
    assert present(modules, ("fcctl.logs.reader", "rosbags.highlevel")) == []
    assert "scipy.linalg" not in modules  # the package, as opposed to its extension module
