"""What importing a module pulls in, each in a fresh interpreter: the core never imports rclpy
(the trainer and the evaluator run without ROS), and what only names a policy never imports
torch (acas-sim starts in half a second instead of 2.5 s, for every encounter it flies)."""
from __future__ import annotations

import subprocess
import sys

import pytest


def imported_after(module: str) -> set[str]:
    code = f"import sys, {module}; print(' '.join(sorted(m.split('.')[0] for m in sys.modules)))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return set(out.stdout.split())


@pytest.mark.parametrize("module", ["acas_dqn_ros.core.policy", "acas_dqn_ros.core.evaluate",
                                    "acas_dqn_ros.core.cycle", "acas_dqn_ros.core.scenario"])
def test_the_core_never_imports_rclpy(module):
    assert "rclpy" not in imported_after(module)


@pytest.mark.parametrize("module", ["acas_dqn_ros.core.shipped", "acas_dqn_ros.core.advisor",
                                    "acas_dqn_ros.core.cycle",
                                    pytest.param("acas_dqn_ros.tools.sim", marks=pytest.mark.ros)])
def test_what_only_names_a_policy_never_imports_torch(module):
    assert "torch" not in imported_after(module)
