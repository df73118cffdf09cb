"""acas-eval on the command line: intruder models by name, a bad name a clear error, the plot."""
from __future__ import annotations

import json
import subprocess
import sys

import pytest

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
    assert report["timing"]["encounters_flown"] == 4 * 600 * 2 * 3  # four sets, COC and the policy, three models
    assert png.stat().st_size > 10_000 and "random_turn_7deg" in proc.stdout
    bad = subprocess.run([sys.executable, "-m", "acas_trainer.evaluate_cli", str(default_weights_path("coherent")),
                          "--intruders", "spiral"], capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "unknown intruder model 'spiral'" in bad.stderr


def test_the_closing_speed_floor_and_the_flight_length_are_flags_the_report_records(tmp_path):
    """The defaults fly slow closures (1 m/s) for 160 s past the latest closest approach and
    count the encounters redrawn as NMACs before the first advisory; the flags give back the
    sets of before (5 m/s, 40 s), with none redrawn."""
    runs = {}
    for name, flags in (("defaults", []), ("before", ["--min-closing-mps", "5", "--post-cpa-s", "40"])):
        out = tmp_path / f"{name}.json"
        proc = subprocess.run([sys.executable, "-m", "acas_trainer.evaluate_cli", str(default_weights_path("coherent")),
                               "--encounters", "3000", "--flat", "--intruders", "straight", "--json", str(out), *flags],
                              capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stderr[-3000:]
        runs[name] = (json.loads(out.read_text()), proc.stdout)
    report, printed = runs["defaults"]
    assert report["sets"]["conflict"]["min_closing_mps"] == 1.0 and report["sets"]["conflict"]["post_cpa_s"] == 160.0
    assert report["excluded_nmac_at_start"]["conflict"] > 0 and "overtaking NMAC RR" in printed
    assert "closing speed >= 1 m/s, flown 160 s" in printed
    before, _ = runs["before"]
    assert before["sets"]["conflict"]["min_closing_mps"] == 5.0 and before["sets"]["conflict"]["post_cpa_s"] == 40.0
    assert before["excluded_nmac_at_start"] == {"conflict": 0, "benign": 0}


def test_the_ownship_speeds_are_a_flag_the_report_records(tmp_path):
    out = tmp_path / "fast_ownship.json"
    proc = subprocess.run([sys.executable, "-m", "acas_trainer.evaluate_cli", str(default_weights_path("coherent")),
                           "--encounters", "800", "--flat", "--intruders", "straight", "--own-speed", "22", "30",
                           "--json", str(out)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    report = json.loads(out.read_text())
    assert report["sets"]["conflict"]["own_speed_mps"] == [22.0, 30.0]
    assert report["policies"]["acas_dqn_coherent"]["conflict"]["alert_rate"] > 0.5
    bad = subprocess.run([sys.executable, "-m", "acas_trainer.evaluate_cli", str(default_weights_path("coherent")),
                          "--encounters", "100", "--own-speed", "30", "8"], capture_output=True, text=True, timeout=120)
    assert bad.returncode != 0 and "own_speed_mps" in bad.stderr


def test_the_reversal_margin_is_a_flag_each_policy_flies_with(tmp_path):
    """--reversal-margin flies each coherent policy with each margin on the same encounters; a
    policy is named by the margins that are not its own (the one its weights file records, as
    the node flies it), a memoryless policy keeps 0, and a margin that charges reversals more
    never reverses more."""
    from acas_dqn_ros.core.policy import QNetworkPolicy

    recorded = QNetworkPolicy.from_file(default_weights_path("coherent")).default_reversal_margin
    assert recorded is not None and 0 < recorded < 1
    out = tmp_path / "margins.json"
    proc = subprocess.run([sys.executable, "-m", "acas_trainer.evaluate_cli", str(default_weights_path("coherent")),
                           str(default_weights_path("paper")), "--encounters", "3000", "--flat", "--intruders",
                           "straight", "--reversal-margin", "0", str(recorded), "1", "--json", str(out)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    policies = json.loads(out.read_text())["policies"]
    assert set(policies) == {"COC", "acas_dqn_coherent+rev0", "acas_dqn_coherent", "acas_dqn_coherent+rev1",
                             "acas_dqn_paper"}
    assert policies["acas_dqn_coherent+rev0"]["conflict"]["reversal_margin"] == 0.0
    assert policies["acas_dqn_coherent"]["conflict"]["reversal_margin"] == recorded
    assert policies["acas_dqn_coherent+rev1"]["conflict"]["reversal_margin"] == 1.0
    assert policies["acas_dqn_paper"]["conflict"]["reversal_margin"] == 0.0
    rates = [policies[name]["conflict"]["reversal_rate"]
             for name in ("acas_dqn_coherent+rev0", "acas_dqn_coherent", "acas_dqn_coherent+rev1")]
    assert rates == sorted(rates, reverse=True)
    # without the flag, each policy flies its own margin
    plain = tmp_path / "plain.json"
    proc = subprocess.run([sys.executable, "-m", "acas_trainer.evaluate_cli", str(default_weights_path("coherent")),
                           "--encounters", "3000", "--flat", "--intruders", "straight", "--json", str(plain)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert json.loads(plain.read_text())["policies"]["acas_dqn_coherent"]["conflict"]["reversal_margin"] == recorded


def test_the_belief_switch_probability_is_a_flag_each_policy_over_the_kind_flies_with(tmp_path):
    """--kind-switch-prob flies a policy over the intruder's kind (here a small network of two
    kinds) once per switch probability on the same encounters, records the belief's settings,
    leaves other policies as they are (the Q-learning network, of one kind), and refuses a
    probability the belief cannot take."""
    import torch

    from acas_dqn_ros.core.advisor import NUM_MODES
    from acas_dqn_ros.core.model import EncounterModel
    from acas_dqn_ros.core.network import QNetwork
    from acas_dqn_ros.core.policy import QNetworkPolicy
    from acas_dqn_ros.core.weights_file import save_weights

    shipped = QNetworkPolicy.from_file(default_weights_path("coherent"))
    model = EncounterModel(shipped.model_config)
    torch.manual_seed(0)
    network = QNetwork([16, 16], model.input_mean, model.input_range, 2 * NUM_MODES, model.input_dim,
                       (1, 2), 2, 0.3)
    kinds = save_weights(tmp_path / "kinds.pt", network, model.config, outputs=shipped.output_space.metadata())
    out = tmp_path / "switch.json"
    one_kind = default_weights_path("coherent").with_name("acas_dqn_coherent_qlearning.pt")
    proc = subprocess.run([sys.executable, "-m", "acas_trainer.evaluate_cli", str(kinds),
                           str(one_kind), "--encounters", "500", "--flat", "--intruders",
                           "straight", "--track-history-periods", "2", "--kind-switch-prob", "0.05", "0.3",
                           "--json", str(out)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    policies = json.loads(out.read_text())["policies"]
    assert set(policies) == {"COC", "kinds+switch0.05", "kinds+switch0.3", "acas_dqn_coherent_qlearning"}
    assert policies["kinds+switch0.3"]["conflict"]["kind_belief"]["switch_prob"] == 0.3
    assert policies["kinds+switch0.05"]["conflict"]["kind_belief"]["prior_straight"] == pytest.approx(0.3)
    assert "kind_belief" not in policies["acas_dqn_coherent_qlearning"]["conflict"]
    bad = subprocess.run([sys.executable, "-m", "acas_trainer.evaluate_cli", str(kinds), "--encounters", "100",
                          "--flat", "--kind-switch-prob", "0.6"], capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "switch_prob must be in (0, 0.5)" in bad.stderr
