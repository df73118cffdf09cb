"""acas-eval on the command line: intruder models by name, a bad name a clear error, the plot."""
from __future__ import annotations

import json
import subprocess
import sys

from acas_dqn_ros.core.policy import default_weights_path


def test_named_intruder_models_a_custom_noise_and_the_plot(tmp_path):
    out, png = tmp_path / "eval.json", tmp_path / "models.png"
    proc = subprocess.run([sys.executable, "-m", "acas_trainer.evaluate_cli", str(default_weights_path("coherent")),
                           "--encounters", "600", "--intruders", "random_turn_7deg", "equipped", "--json", str(out),
                           "--plot", str(png)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    report = json.loads(out.read_text())
    assert list(report["intruder_models"]) == ["straight", "random_turn_7deg", "equipped"]  # straight first, always
    assert report["intruder_models"]["random_turn_7deg"]["intruder"]["bank_noise_deg"] == 7.0
    assert report["timing"]["encounters_flown"] == 2 * 600 * 2 * 3
    assert png.stat().st_size > 10_000 and "random_turn_7deg" in proc.stdout
    bad = subprocess.run([sys.executable, "-m", "acas_trainer.evaluate_cli", str(default_weights_path("coherent")),
                          "--intruders", "spiral"], capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "unknown intruder model 'spiral'" in bad.stderr
