"""Build of the compiled simulation kernels `fcctl._sim` (everything else is pyproject.toml).

The module includes Pinocchio's C++ headers (header-only: it does not link the `pin` wheel's
library, so it works with whatever `pin` is installed at run time). The headers, and the Eigen
and Boost headers they need, come from the cmeel wheels listed as build requirements.

The module is optional: without a C++17 compiler (or without the headers) the install still
succeeds, and fcctl runs its Python plant instead, saying so (fcctl/compiled.py). The sources
(fcctl/csrc) are compiled in parallel, one process per core: each includes Pinocchio's
templates and takes long on its own.

The field lists of the config structs the kernels read (fcctl/csrc/config.hpp) are generated
from the pydantic models before compiling (fcctl/csrc/generate_config.py, loaded by path: this
build environment has neither pydantic nor fcctl's dependencies) into the build's temporary
directory, which is then on the include path.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

from pybind11.setup_helpers import ParallelCompile, Pybind11Extension, build_ext
from setuptools import setup

# Largest first: ParallelCompile hands the files out in this order, and plant.cpp alone takes
# about half of the compile time; started first, it overlaps the others.
SOURCES = sorted(
    (str(p) for p in Path("fcctl/csrc").glob("*.cpp")),
    key=lambda name: (-Path(name).stat().st_size, name),
)
HEADERS = sorted(str(p) for p in Path("fcctl/csrc").glob("*.hpp"))
GENERATOR = Path("fcctl/csrc/generate_config.py")


def generator() -> ModuleType:
    """fcctl/csrc/generate_config.py, imported by its path (importing fcctl would need its
    dependencies)."""
    spec = importlib.util.spec_from_file_location("fcctl_generate_config", GENERATOR)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


class BuildKernels(build_ext):
    """pybind11's build_ext, which first writes the generated header into build_temp."""

    def build_extensions(self) -> None:
        include = Path(self.build_temp) / "generated"
        generator().write_header(include, Path("."))
        for ext in self.extensions:
            ext.include_dirs.append(str(include))
        super().build_extensions()


def cmeel_include() -> str | None:
    """The `cmeel.prefix/include` directory of the build environment with all three."""
    needed = ("pinocchio/multibody.hpp", "eigen3/Eigen/Core", "boost/version.hpp")
    for entry in sys.path:
        include = Path(entry) / "cmeel.prefix" / "include"
        if all((include / name).is_file() for name in needed):
            return str(include)
    return None


def kernels() -> list[Pybind11Extension]:
    include = cmeel_include()
    if include is None:
        print(
            "warning: fcctl's compiled kernels are not built: the build environment lacks the "
            "Pinocchio, Eigen and Boost headers of the cmeel wheels (libpinocchio, cmeel-eigen, "
            "cmeel-boost; build requirements in pyproject.toml); fcctl will run its Python plant",
            file=sys.stderr,
        )
        return []
    return [
        Pybind11Extension(
            "fcctl._sim",
            SOURCES,
            # The models the field lists come from: a changed field rebuilds the kernels.
            depends=[*HEADERS, str(GENERATOR), *generator().model_sources()],
            include_dirs=[include, f"{include}/eigen3"],
            define_macros=[
                # What Pinocchio's CMake target pinocchio_headers asks of every user.
                ("BOOST_MPL_LIMIT_LIST_SIZE", "30"),
                ("BOOST_MPL_LIMIT_VECTOR_SIZE", "30"),
                ("BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", None),
                ("BOOST_FUSION_INVOKE_MAX_ARITY", "12"),
                ("NDEBUG", None),  # Eigen's internal asserts off; Pinocchio's argument checks stay
            ],
            # -g0: no debug information, which costs build time for every template instance.
            # -O2: as fast at run time as -O3 (`fcctl bench`), and about a sixth less to compile.
            extra_compile_args=["-O2", "-g0"],
            cxx_std=17,
            # A failing compiler (none installed, no C++17) is a warning, not a failed install.
            optional=True,
        )
    ]


ParallelCompile("FCCTL_BUILD_JOBS", default=0).install()  # default: one job per core
setup(ext_modules=kernels(), cmdclass={"build_ext": BuildKernels})
