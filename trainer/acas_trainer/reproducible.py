"""The same bits on every x86-64 CPU: numpy's kernels held below AVX-512 for the commands whose
outputs a shipped policy records the checksum of.

numpy dispatches its float64 exp, log and tan (among others) to AVX-512 kernels where the CPU
has them, and those round differently in the last bit from the AVX2 kernels every other x86-64
CPU of the last decade runs. Value iteration carries such bits on: a score table solved on an
AVX-512 machine differed from the same solve on an AVX2 one by more than 0.01 in 0.2 % of its
values (up to 0.4), and the shipped default's record (its kinds' table checksums) could not be
re-made there; with numpy's AVX-512
targets disabled the same machine re-makes the recorded tables and the shipped network's first
steps bit for bit (docs/results.md, "The same tables on every x86-64 CPU").
numpy reads its dispatch from NPY_DISABLE_CPU_FEATURES once, at import, so a command that
needs it re-executes itself with the variable set before anything else runs.
"""
from __future__ import annotations

import os
import sys

NUMPY_AVX512_TARGETS = ("X86_V4", "AVX512_ICL", "AVX512_SPR")
"""numpy's dispatch targets above AVX2 (X86_V3) on x86-64 (numpy 2.x names)."""
PINNED_MARK = "ACAS_NUMPY_DISPATCH_PINNED"


def numpy_dispatch_targets() -> list[str]:
    """numpy's dispatch targets in force in this process (its build's, less those the CPU lacks
    or NPY_DISABLE_CPU_FEATURES disables)."""
    try:
        from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__
    except ImportError:  # numpy 1.x
        from numpy.core._multiarray_umath import __cpu_dispatch__, __cpu_features__
    return [target for target in __cpu_dispatch__ if __cpu_features__.get(target)]


def numpy_avx512_targets_in_force() -> list[str]:
    return [target for target in numpy_dispatch_targets() if target in NUMPY_AVX512_TARGETS]


def pin_numpy_dispatch(argv: list[str] | None) -> None:
    """For a command run as its own process (argv None, as a console script or `python -m`
    calls main): if numpy's AVX-512 kernels are in force, run the same command line again in
    this process with them disabled (os.execve; nothing of this process is kept). Called with
    argv (main() called from Python, a test) it changes nothing: that process's numpy is
    already loaded."""
    if argv is not None or os.environ.get(PINNED_MARK):
        return
    in_force = numpy_avx512_targets_in_force()
    if not in_force:
        return
    env = dict(os.environ)
    env["NPY_DISABLE_CPU_FEATURES"] = " ".join(filter(None, [env.get("NPY_DISABLE_CPU_FEATURES", ""), *in_force]))
    env[PINNED_MARK] = "1"
    sys.stdout.flush()
    sys.stderr.flush()
    os.execve(sys.executable, sys.orig_argv, env)
