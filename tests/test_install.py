"""fcctl installs where no C++ compiler exists, and then runs its Python plant, saying so.

A fresh virtual environment sees this environment's packages (the dependencies, pip,
setuptools and pybind11: nothing is downloaded) and gets fcctl installed from a copy of the
repository, with CC and CXX pointing at a program that fails. The install must succeed without
the compiled kernels, and the main job must run on the Python plant and say so once.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import venv
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
#: What a copy of the repository leaves out: built and generated files, environments, runs.
NOT_COPIED = shutil.ignore_patterns(
    ".git",
    ".venv",
    ".v",
    "build",
    "runs",
    "*.egg-info",
    "__pycache__",
    "*.so",
    ".hypothesis",
    ".mypy_cache",
    ".ruff_cache",
    ".pytest_cache",
)


def _environment(tmp_path: Path) -> tuple[Path, dict[str, str]]:
    """A venv whose site-packages also reads this environment's, and an environment for its
    processes in which every compiler fails."""
    prefix = tmp_path / "venv"
    venv.create(prefix, with_pip=False)  # pip, setuptools, pybind11 come from this environment
    python = prefix / "bin" / "python"
    purelib = subprocess.run(
        [python, "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout.strip()
    # Only site directories: neither the working directory nor this checkout (PYTHONPATH).
    seen = [entry for entry in sys.path if "site-packages" in entry and Path(entry).is_dir()]
    (Path(purelib) / "outer_environment.pth").write_text("\n".join(seen) + "\n")
    failing = tmp_path / "no-compiler"
    failing.write_text("#!/bin/sh\necho 'no compiler here' >&2\nexit 1\n")
    failing.chmod(0o755)
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env.update(CC=str(failing), CXX=str(failing), PATH=f"{prefix / 'bin'}:{env['PATH']}")
    return prefix, env


def test_without_a_compiler_fcctl_installs_and_runs_the_python_plant(tmp_path: Path) -> None:
    source = tmp_path / "repository"
    shutil.copytree(REPO, source, ignore=NOT_COPIED)
    prefix, env = _environment(tmp_path)
    work = tmp_path / "work"  # a directory of its own: no `fcctl` in it to import from
    work.mkdir()
    python = str(prefix / "bin" / "python")
    install = subprocess.run(
        [python, "-m", "pip", "install", "--no-deps", "--no-build-isolation", "-v", "-e", source],
        env=env,
        capture_output=True,
        text=True,
    )
    assert install.returncode == 0, install.stdout[-3000:] + install.stderr[-3000:]
    assert "no compiler here" in install.stdout + install.stderr  # the build did try
    probe = "import fcctl, importlib.util as u; print(fcctl.__file__, u.find_spec('fcctl._sim'))"
    where = subprocess.run(
        [python, "-c", probe],
        env=env,
        cwd=work,
        check=True,
        capture_output=True,
        text=True,
    ).stdout.split()
    assert Path(where[0]).is_relative_to(source)  # this install, not another fcctl
    assert where[1] == "None"  # no compiled module

    fcctl = str(prefix / "bin" / "fcctl")
    version = subprocess.run(
        [fcctl, "--version"], env=env, cwd=work, capture_output=True, text=True
    )
    assert version.returncode == 0, version.stderr
    assert "plant engine: python (fcctl._sim is not built" in version.stdout

    run = subprocess.run(
        [fcctl, "simulate", "--out", "run"], env=env, cwd=work, capture_output=True, text=True
    )
    assert run.returncode == 0, run.stderr[-3000:]
    summary = json.loads((work / "run" / "summary.json").read_text())
    assert summary["status"] == "complete"
    assert run.stderr.count("Python plant") == 1, run.stderr
    assert "warning: fcctl runs the Python plant" in run.stderr

    # The shipped configs by the paths the docs give, from a directory that is not the
    # repository (the editable install's package data is the copy's fcctl/configs).
    listed = subprocess.run(
        [fcctl, "configs", "--json"], env=env, cwd=work, capture_output=True, text=True
    )
    assert listed.returncode == 0, listed.stderr
    names = [c["name"] for c in json.loads(listed.stdout)["configs"]]
    assert "paper/form_fit.yaml" in names
    valid = subprocess.run(
        [fcctl, "validate", "configs/paper/form_fit.yaml", "--json"],
        env=env,
        cwd=work,
        capture_output=True,
        text=True,
    )
    assert valid.returncode == 0, valid.stderr
    document = json.loads(valid.stdout)
    assert document["config"]["name"] == "form_fit"
    assert Path(document["source"]).is_relative_to(source)


def test_a_plain_install_finds_the_shipped_configs_from_any_directory(tmp_path: Path) -> None:
    """A wheel (not an editable install) carries the configs as package data: the paths the
    docs give work from a directory that is not the repository."""
    source = tmp_path / "repository"
    shutil.copytree(REPO, source, ignore=NOT_COPIED)
    prefix, env = _environment(tmp_path)
    python = str(prefix / "bin" / "python")
    wheels = tmp_path / "wheels"
    build = subprocess.run(
        [python, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-w", wheels, source],
        env=env,
        capture_output=True,
        text=True,
    )
    assert build.returncode == 0, build.stdout[-3000:] + build.stderr[-3000:]
    (wheel,) = wheels.glob("fcctl-*.whl")
    install = subprocess.run(
        [python, "-m", "pip", "install", "--no-deps", wheel],
        env=env,
        capture_output=True,
        text=True,
    )
    assert install.returncode == 0, install.stdout[-3000:] + install.stderr[-3000:]
    work = tmp_path / "work"
    work.mkdir()
    fcctl = str(prefix / "bin" / "fcctl")
    listed = subprocess.run(
        [fcctl, "configs", "--json"], env=env, cwd=work, capture_output=True, text=True
    )
    assert listed.returncode == 0, listed.stderr
    shipped = {c["name"]: Path(c["path"]) for c in json.loads(listed.stdout)["configs"]}
    ours = {p.relative_to(REPO / "configs").as_posix() for p in (REPO / "configs").rglob("*.*")}
    assert set(shipped) == ours
    assert all(path.is_relative_to(prefix) and path.is_file() for path in shipped.values())
    for name in ("configs/paper/form_fit.yaml", "examples/full_contact", "point_surface"):
        valid = subprocess.run(
            [fcctl, "validate", name, "--json"], env=env, cwd=work, capture_output=True, text=True
        )
        assert valid.returncode == 0, valid.stderr
        document = json.loads(valid.stdout)
        assert Path(document["source"]).is_relative_to(prefix), document["source"]
        assert Path(document["config"]["robot"]["urdf"]).is_relative_to(prefix)
