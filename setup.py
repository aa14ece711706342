"""The optional compiled kernels (everything else is in pyproject.toml).

``joulepath.timelaw.solvers._jerk_native`` (the banded solver's jerk rows in C) is built
when a C compiler is there; where the build fails the install goes on without it and the
same arithmetic runs in NumPy (``optional=True``; ``_banded_jerk.NATIVE`` says which).
"""

import sys

from setuptools import Extension, setup

# IEEE double arithmetic as written: no FMA contraction (the kernels give NumPy's bits)
FLAGS = [] if sys.platform == "win32" else ["-O3", "-ffp-contract=off"]

setup(ext_modules=[Extension("joulepath.timelaw.solvers._jerk_native",
                             ["src/joulepath/timelaw/solvers/_jerk_native.c"],
                             extra_compile_args=FLAGS, optional=True)])
