"""The reversal margin a weights file records with its network (decision_rule): the margin the
Advisor, a banded policy, the evaluator's naming and the ONNX export fly it with unless told
otherwise; a bad record is refused at load with what is wrong."""
import numpy as np
import pytest
import torch

from acas_dqn_ros.core.advisor import (DEFAULT_REVERSAL_MARGIN, MODE_NAMES, Advisor, online_costs,
                                       output_space, policy_reversal_margin)
from acas_dqn_ros.core.model import EncounterModel
from acas_dqn_ros.core.network import QNetwork
from acas_dqn_ros.core.policy import QNetworkPolicy
from acas_dqn_ros.core.weights_file import WeightsFileError, save_weights


def _weights(tmp_path, name="w.pt", kind="coherent", model_config=None, **extra):
    model = EncounterModel(model_config)
    torch.manual_seed(0)
    space = output_space(kind)
    network = QNetwork([16, 16], model.input_mean, model.input_range, space.n_outputs, model.input_dim)
    return save_weights(tmp_path / name, network, model.config, outputs=space.metadata(), **extra)


def test_a_recorded_margin_is_the_advisors_default_and_an_explicit_one_overrides_it(tmp_path):
    policy = QNetworkPolicy.from_file(_weights(tmp_path, decision_rule={"reversal_margin": 0.25}))
    assert policy.default_reversal_margin == 0.25 == policy_reversal_margin(policy)
    assert Advisor(policy).reversal_margin == 0.25
    assert Advisor(policy, reversal_margin=0.0).reversal_margin == 0.0
    rows = np.array([[1500.0, 0.3, 3.0, 15.0, 15.0]])
    mode = MODE_NAMES.index("LEFT_10")
    against = online_costs(0.0, 1.0)[mode] < 0
    np.testing.assert_allclose(Advisor(policy, 0.0).q_values(rows, mode)[0],
                               Advisor(policy, 0.0, reversal_margin=0.0).q_values(rows, mode)[0]
                               + np.where(against, -0.25, 0.0))


def test_a_file_without_a_record_keeps_the_margin_of_before(tmp_path):
    policy = QNetworkPolicy.from_file(_weights(tmp_path))
    assert policy.default_reversal_margin is None
    assert Advisor(policy).reversal_margin == policy_reversal_margin(policy) == DEFAULT_REVERSAL_MARGIN == 0.0


@pytest.mark.parametrize("rule,why", [({"reversal_margin": -0.5}, "must be a number >= 0"),
                                      ({"reversal_margin": "0.25"}, "must be a number >= 0"),
                                      ({"reversal_margin": float("inf")}, "must be a number >= 0"),
                                      ([0.25], "must be a mapping")])
def test_a_bad_record_is_refused_at_load_saying_what_is_wrong(tmp_path, rule, why):
    with pytest.raises(WeightsFileError, match=why):
        QNetworkPolicy.from_file(_weights(tmp_path, decision_rule=rule))


def test_a_memoryless_network_may_record_no_margin_but_0(tmp_path):
    assert QNetworkPolicy.from_file(_weights(tmp_path, "a.pt", "memoryless",
                                             decision_rule={"reversal_margin": 0.0})).default_reversal_margin == 0.0
    with pytest.raises(WeightsFileError, match="no advisory mode"):
        QNetworkPolicy.from_file(_weights(tmp_path, "b.pt", "memoryless", decision_rule={"reversal_margin": 0.5}))


def test_a_banded_policy_flies_its_main_bands_recorded_margin(tmp_path):
    from acas_dqn_ros.core.policy import BandedPolicy, default_policy_path, envelope_band_paths, load_policy_file

    drone_band = load_policy_file(default_policy_path("dqn", "coherent")).model_config
    main = QNetworkPolicy.from_file(_weights(tmp_path, model_config=drone_band,
                                             decision_rule={"reversal_margin": 0.4}))
    bands = [load_policy_file(p, "table") for p in envelope_band_paths("coherent")]
    assert Advisor(BandedPolicy([main] + bands)).reversal_margin == 0.4


def test_the_evaluator_names_a_policy_by_the_margins_that_are_not_its_own(tmp_path):
    from acas_trainer.evaluate_cli import load_advisor

    path = _weights(tmp_path, "net.pt", decision_rule={"reversal_margin": 0.25})
    assert load_advisor(path).reversal_margin == 0.25
    assert load_advisor(path, reversal_margin=0.25).name == "net"
    assert load_advisor(path, reversal_margin=0.0).name == "net+rev0"


def test_the_onnx_export_decides_with_the_recorded_margin(tmp_path):
    ort = pytest.importorskip("onnxruntime")
    import onnx

    from acas_dqn_ros.core.advisor import mode_of
    from acas_trainer.train import export_all

    path = _weights(tmp_path, decision_rule={"reversal_margin": 3.0})
    onnx_path, _ = export_all(path)
    assert {p.key: p.value for p in onnx.load(str(onnx_path)).metadata_props}["reversal_margin"] == "3.0"
    policy = QNetworkPolicy.from_file(path)
    rng = np.random.default_rng(4)
    n = 400
    states = EncounterModel().random_states(n, rng)
    states[:, 0] = rng.uniform(200.0, 2000.0, n)
    prev, sense = rng.integers(0, 6, n), rng.integers(-1, 2, n)
    sess = ort.InferenceSession(str(onnx_path), providers=["CPUExecutionProvider"])
    q, advisory = sess.run(["q_values", "advisory"], {"state": states.astype(np.float32),
                                                      "prev_advisory": prev.astype(np.int64),
                                                      "last_sense": sense.astype(np.int64)})
    modes = mode_of(prev, sense)
    recorded = Advisor(policy).decide(states, modes)
    np.testing.assert_allclose(q, recorded[2], atol=1e-5)
    plain = Advisor(policy, reversal_margin=0.0).decide(states, modes)[2]
    assert np.abs(q - plain).max() > 2.9  # the margin is in the export's Q, not only in its metadata
