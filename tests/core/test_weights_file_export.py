"""Weights file round trip, its errors, and the ONNX and NNet exports agreeing with it."""
import json

import numpy as np
import pytest
import torch
from acas_dqn_ros.core.actions import ACTION_NAMES, COC, STATE_NAMES
from acas_dqn_ros.core.advisor import INITIAL_MODE, Advisor
from acas_dqn_ros.core.weights_file import WeightsFileError, load_weights, save_weights
from acas_dqn_ros.core.export import NNetModel, export_nnet, export_onnx
from acas_dqn_ros.core.model import EncounterModel
from acas_dqn_ros.core.network import QNetwork
from acas_dqn_ros.core.policy import QNetworkPolicy


@pytest.fixture
def weights(tmp_path):
    torch.manual_seed(0)
    model = EncounterModel()
    net = QNetwork([32, 16], model.state_mean, model.state_range)
    return save_weights(tmp_path / "w.pt", net, model.config, seed=5, train_config={"note": "test"},
                        code_version="test"), net


def test_round_trip_is_self_describing(weights):
    path, net = weights
    loaded, meta = load_weights(path)
    x = torch.tensor([[1200.0, 0.3, -2.0, 12.0, 18.0]])
    torch.testing.assert_close(loaded(x), net(x))
    assert [a["name"] for a in meta["actions"]] == list(ACTION_NAMES)
    assert meta["state_names"] == list(STATE_NAMES)
    assert meta["architecture"]["hidden_sizes"] == [32, 16]
    assert meta["dt_s"] == 5.0 and meta["seed"] == 5
    assert meta["normalization"]["mean"][0] == 1500.0
    # loads with weights_only=True by itself, no project code needed
    raw = torch.load(path, weights_only=True)
    assert raw["format"] == "acas-dqn-weights"


def test_missing_file(tmp_path):
    with pytest.raises(WeightsFileError, match="not found"):
        load_weights(tmp_path / "nope.pt")


def test_truncated_file(weights, tmp_path):
    path, _ = weights
    data = path.read_bytes()
    bad = tmp_path / "truncated.pt"
    bad.write_bytes(data[: len(data) // 2])
    with pytest.raises(WeightsFileError, match="truncated or not a torch weights file"):
        load_weights(bad)


def test_not_a_weights_file(tmp_path):
    other = tmp_path / "other.pt"
    torch.save({"hello": torch.zeros(3)}, other)
    with pytest.raises(WeightsFileError, match="format tag"):
        load_weights(other)


def _rewrite(path, tmp_path, mutate):
    payload = torch.load(path, weights_only=True)
    mutate(payload)
    out = tmp_path / "mutated.pt"
    torch.save(payload, out)
    return out


def test_wrong_action_order(weights, tmp_path):
    path, _ = weights

    def swap(p):
        p["actions"][0], p["actions"][4] = p["actions"][4], p["actions"][0]
    with pytest.raises(WeightsFileError, match="action order"):
        load_weights(_rewrite(path, tmp_path, swap))


def test_wrong_state_layout(weights, tmp_path):
    path, _ = weights

    def swap(p):
        p["state_names"] = ["x_m", "y_m", "psi_rad", "v_own_mps", "v_int_mps"]
    with pytest.raises(WeightsFileError, match="state layout"):
        load_weights(_rewrite(path, tmp_path, swap))


def test_tensors_not_matching_architecture(weights, tmp_path):
    path, _ = weights

    def widen(p):
        p["architecture"]["hidden_sizes"] = [64, 16]
    with pytest.raises(WeightsFileError, match="do not fit the declared architecture"):
        load_weights(_rewrite(path, tmp_path, widen))


def test_onnx_and_nnet_give_the_same_q_values(weights, tmp_path):
    import onnx
    import onnxruntime as ort

    path, _ = weights
    policy = QNetworkPolicy.from_file(path)
    model = EncounterModel()
    onnx_path = export_onnx(policy.network, tmp_path / "w.onnx", {"dt_s": 5.0})
    nnet_path = export_nnet(policy.network, tmp_path / "w.nnet", model.state_low, model.state_high)
    states = model.random_states(500, np.random.default_rng(0))
    q_pt = policy.values(states)
    sess = ort.InferenceSession(str(onnx_path), providers=["CPUExecutionProvider"])
    q_onnx, advisory = sess.run(["q_values", "advisory"], {"state": states.astype(np.float32)})
    q_nnet = NNetModel(nnet_path).evaluate(states)
    np.testing.assert_allclose(q_onnx, q_pt, rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(q_nnet, q_pt, rtol=1e-5, atol=1e-5)
    assert (q_onnx.argmax(1) == q_pt.argmax(1)).all()
    np.testing.assert_array_equal(advisory, Advisor(policy, 0.0).decide(states, INITIAL_MODE)[0])
    meta = {p.key: p.value for p in onnx.load(str(onnx_path)).metadata_props}
    assert json.loads(meta["action_order"]) == list(ACTION_NAMES)
    assert json.loads(meta["state_units"]) == ["m", "rad", "rad", "m/s", "m/s"]
    inp = sess.get_inputs()[0]
    assert inp.name == "state" and inp.shape[1] == 5


def test_policy_gives_coc_beyond_range(weights):
    from acas_dqn_ros.core.actions import COC
    path, _ = weights
    policy = QNetworkPolicy.from_file(path)
    states = np.array([[3500.0, 0.0, np.pi, 15.0, 15.0], [np.nan, 0.0, 0.0, 15.0, 15.0]])
    codes, modes, _ = Advisor(policy, 0.0).decide(states, INITIAL_MODE)
    assert (codes == COC).all() and (modes == INITIAL_MODE).all()


def test_coherent_exports_are_the_advisor(tmp_path):
    """The coherent ONNX takes state, prev_advisory, last_sense and gives the advisor's Q (costs
    and margin included) and advisory, COC beyond range included; one NNet per mode."""
    import onnxruntime as ort
    from acas_dqn_ros.core.advisor import MODE_ADVISORY, MODE_NAMES, MODE_SENSE, NUM_MODES, mode_of, output_space
    from acas_dqn_ros.core.network import QNetwork

    model = EncounterModel()
    torch.manual_seed(0)
    network = QNetwork([32, 32], model.state_mean, model.state_range, NUM_MODES)
    space = output_space("coherent")
    policy = QNetworkPolicy(network, model.config, "coh", {}, space)
    margin, reversal_margin = 0.05, 0.7
    advisor = Advisor(policy, margin, reversal_margin=reversal_margin)
    onnx_path = export_onnx(network, tmp_path / "c.onnx", space=space, coc_margin=margin,
                            range_max_m=model.config.range_max_m, reversal_margin=reversal_margin)
    rng = np.random.default_rng(5)
    n = 2000
    states = model.random_states(n, rng)
    states[:50, 0] = rng.uniform(3001.0, 5000.0, 50)  # beyond the modelled range: COC
    prev = rng.integers(0, 6, n)
    sense = rng.integers(-1, 2, n)
    modes = mode_of(prev, sense)
    sess = ort.InferenceSession(str(onnx_path), providers=["CPUExecutionProvider"])
    assert [i.name for i in sess.get_inputs()] == ["state", "prev_advisory", "last_sense"]
    q, advisory = sess.run(["q_values", "advisory"], {"state": states.astype(np.float32),
                                                      "prev_advisory": prev.astype(np.int64),
                                                      "last_sense": sense.astype(np.int64)})
    codes, _, q_ref = advisor.decide(states, modes)
    np.testing.assert_allclose(q, q_ref, atol=1e-5)
    assert (advisory == codes).mean() > 0.999  # float32 ties aside
    assert (advisory[:50] == COC).all()
    for mode in (0, 3, 7, 9):
        path = export_nnet(network, tmp_path / f"m{mode}.nnet", model.state_low, model.state_high,
                           space=space, mode=mode)
        inside = states[50:]
        np.testing.assert_allclose(NNetModel(path).evaluate(inside), Advisor(policy, 0.0, reversal_margin=0.0).q_values(inside, mode),
                                   atol=1e-5)
    assert MODE_NAMES[int(mode_of(MODE_ADVISORY[3], MODE_SENSE[3]))] == MODE_NAMES[3]


@pytest.mark.parametrize("variant", ["coherent", "paper"])
def test_shipped_onnx_advisory_is_what_the_node_issues(variant):
    import onnxruntime as ort

    from acas_dqn_ros.core.advisor import mode_of
    from acas_dqn_ros.core.policy import default_weights_path

    path = default_weights_path(variant)
    policy = QNetworkPolicy.from_file(path)
    advisor = Advisor(policy)  # the node's default online costs
    model = EncounterModel(policy.model_config)
    rng = np.random.default_rng(11)
    states = model.random_states(5000, rng)
    states[:100, 0] = 3500.0
    sess = ort.InferenceSession(str(path.with_suffix(".onnx")), providers=["CPUExecutionProvider"])
    feed = {"state": states.astype(np.float32)}
    modes, tau = INITIAL_MODE, None
    if policy.vertical:  # state [N, 8]: the horizontal five, h_m, vz_own_mps, vz_int_mps; tau inside
        h = rng.uniform(-200.0, 200.0, len(states))
        h[rng.random(len(states)) < 0.3] = 0.0
        h[100:200] = np.nan  # altitude unknown: co-altitude
        vz = rng.uniform(-4.0, 4.0, (2, len(states)))
        feed["state"] = np.column_stack([states, h, vz[0], vz[1]]).astype(np.float32)
        tau = advisor.tau_s(h, vz[0], vz[1])
        assert np.isinf(tau).mean() > 0.2 and (tau[100:200] == 0).all()
    share = None
    if policy.kind_belief is not None:  # a network of both intruder kinds: each state's belief is an input
        share = rng.uniform(0.05, 0.95, len(states))
        feed["straight_belief"] = share.astype(np.float32)
    if variant == "coherent":
        prev, sense = rng.integers(0, 6, len(states)), rng.integers(-1, 2, len(states))
        feed.update(prev_advisory=prev, last_sense=sense)
        modes = mode_of(prev, sense)
    _, advisory = sess.run(["q_values", "advisory"], feed)
    codes = advisor.decide(states, modes, tau, kind_share=share)[0]
    assert (advisory == codes).mean() > 0.999
    assert (advisory[:100] == COC).all()
    if tau is not None:
        assert (advisory[np.isinf(tau)] == COC).all()  # no vertical conflict within the horizon
