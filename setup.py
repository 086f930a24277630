"""Build of the compiled simulation kernels `fcctl._sim` (everything else is pyproject.toml).

The module includes Pinocchio's C++ headers (header-only: it does not link the `pin` wheel's
library, so it works with whatever `pin` is installed at run time). The headers, and the Eigen
and Boost headers they need, come from the cmeel wheels listed as build requirements.
"""

from __future__ import annotations

import sys
from pathlib import Path

from pybind11.setup_helpers import Pybind11Extension, build_ext
from setuptools import setup


def cmeel_include() -> str:
    """The `cmeel.prefix/include` directory of the build environment with all three."""
    needed = ("pinocchio/multibody.hpp", "eigen3/Eigen/Core", "boost/version.hpp")
    for entry in sys.path:
        include = Path(entry) / "cmeel.prefix" / "include"
        if all((include / name).is_file() for name in needed):
            return str(include)
    raise RuntimeError(
        "fcctl's build needs the Pinocchio, Eigen and Boost headers of the cmeel wheels "
        "(libpinocchio, cmeel-eigen, cmeel-boost; build requirements in pyproject.toml); "
        f"none of {sys.path} holds all of {needed} under cmeel.prefix/include"
    )


include = cmeel_include()
kernels = Pybind11Extension(
    "fcctl._sim",
    ["fcctl/_sim.cpp"],
    include_dirs=[include, f"{include}/eigen3"],
    define_macros=[
        # What Pinocchio's CMake target pinocchio_headers asks of every user.
        ("BOOST_MPL_LIMIT_LIST_SIZE", "30"),
        ("BOOST_MPL_LIMIT_VECTOR_SIZE", "30"),
        ("BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", None),
        ("BOOST_FUSION_INVOKE_MAX_ARITY", "12"),
        ("NDEBUG", None),  # Eigen's internal asserts off; Pinocchio's argument checks stay
    ],
    extra_compile_args=["-O3"],
    cxx_std=17,
)

setup(ext_modules=[kernels], cmdclass={"build_ext": build_ext})
