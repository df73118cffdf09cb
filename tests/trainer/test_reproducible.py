"""The table solve's numpy kernels held below AVX-512 (acas_trainer.reproducible): a command run
as its own process re-executes itself with them off, a call from Python changes nothing."""
import json
import os
import subprocess
import sys

from acas_trainer.reproducible import (NUMPY_AVX512_TARGETS, numpy_avx512_targets_in_force, numpy_dispatch_targets,
                                       pin_numpy_dispatch)

PROBE = ("import json, numpy as np, sys; from acas_trainer.reproducible import pin_numpy_dispatch, "
         "numpy_dispatch_targets; pin_numpy_dispatch(None); "
         "print(json.dumps({'targets': numpy_dispatch_targets(), 'argv': sys.argv[1:], "
         "'exp': float(np.exp(np.linspace(-5, 5, 4097)).sum())}))")


def _run(env_extra=None):
    env = {k: v for k, v in os.environ.items() if k not in ("NPY_DISABLE_CPU_FEATURES", "ACAS_NUMPY_DISPATCH_PINNED")}
    env.update(env_extra or {})
    out = subprocess.run([sys.executable, "-c", PROBE, "--flag", "value"], capture_output=True, text=True, env=env,
                         timeout=120, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_a_commands_own_process_runs_without_numpys_avx512_kernels_and_keeps_its_arguments():
    pinned = _run()
    assert not set(pinned["targets"]) & set(NUMPY_AVX512_TARGETS)
    assert pinned["argv"] == ["--flag", "value"]  # the same command line, run again
    # what the pin gives is what a machine without AVX-512 computes: numpy's AVX2 kernels
    # (on a CPU without AVX-512 there is nothing to disable: both runs are the plain one)
    in_force = numpy_avx512_targets_in_force()
    by_hand = _run({"NPY_DISABLE_CPU_FEATURES": " ".join(in_force)} if in_force else None)
    assert by_hand["exp"] == pinned["exp"]


def test_a_call_from_python_changes_nothing():
    before = numpy_dispatch_targets()
    pin_numpy_dispatch(["--config", "x.yaml"])  # would replace this process if it acted
    assert numpy_dispatch_targets() == before
