"""The network's periodic angle inputs and its two kinds' outputs: the torch pass, the plain
ReLU MLP every export reads (QNetwork.relu_mlp_layers), the weights file and the policy agree."""
import numpy as np
import pytest
import torch

from acas_dqn_ros.core.actions import PSI, THETA
from acas_dqn_ros.core.advisor import INITIAL_MODE, NUM_MODES, Advisor, output_space
from acas_dqn_ros.core.config import EncounterModelConfig
from acas_dqn_ros.core.export import NNetModel, export_nnet, export_onnx
from acas_dqn_ros.core.model import EncounterModel
from acas_dqn_ros.core.network import QNetwork, normalize_states, periodic_pair, relu_mlp_forward
from acas_dqn_ros.core.policy import QNetworkPolicy, load_policy_file
from acas_dqn_ros.core.weights_file import WeightsFileError, save_weights


def _network(model, n_kinds=1, periodic=(THETA, PSI), seed=0):
    torch.manual_seed(seed)
    return QNetwork([24, 24], model.input_mean, model.input_range, NUM_MODES * n_kinds, model.input_dim, periodic,
                    n_kinds, 0.3 if n_kinds == 2 else None)


def _torch_values(network, states):
    with torch.no_grad():
        return network(torch.as_tensor(states, dtype=torch.float32)).double().numpy()


def test_the_periodic_pair_is_one_to_one_around_the_circle_and_meets_at_pi():
    angles = np.linspace(-np.pi, np.pi, 3601)
    c, s = periodic_pair(angles)
    assert np.allclose([c[0], s[0]], [c[-1], s[-1]], atol=1e-12)  # +pi and -pi are one direction
    assert np.allclose(np.abs(c) + np.abs(s), 1.0)  # on the unit diamond
    pairs = np.round(np.stack([c[:-1], s[:-1]], axis=1), 9)
    assert len(np.unique(pairs, axis=0)) == len(pairs)  # no two directions share a pair
    step = np.hypot(np.diff(c), np.diff(s))
    assert step.max() < 2.5 * np.diff(angles)[0]  # continuous: no jump anywhere
    tc, ts = periodic_pair(torch.as_tensor(angles))
    np.testing.assert_allclose(tc.numpy(), c, atol=1e-12)
    np.testing.assert_allclose(ts.numpy(), s, atol=1e-12)


def test_a_periodic_network_answers_plus_and_minus_pi_alike_and_is_a_plain_relu_mlp():
    model = EncounterModel(EncounterModelConfig(tau_max_s=40.0))
    network = _network(model)
    states = np.column_stack([model.random_states(500, np.random.default_rng(1)),
                              np.random.default_rng(2).uniform(0, 40, 500)])
    behind, other_side = states.copy(), states.copy()
    behind[:, THETA], other_side[:, THETA] = np.pi, -np.pi
    behind[:, PSI], other_side[:, PSI] = np.pi, -np.pi
    np.testing.assert_array_equal(_torch_values(network, behind), _torch_values(network, other_side))
    raw = QNetwork([24, 24], model.input_mean, model.input_range, NUM_MODES, model.input_dim)
    assert not np.allclose(_torch_values(raw, behind), _torch_values(raw, other_side), atol=1e-3)  # the raw seam
    layers = network.relu_mlp_layers()
    assert len(layers) == len(network.linear_layers()) + 1  # the encoding is one fixed ReLU layer in front
    folded = relu_mlp_forward([w for w, _ in layers], [b for _, b in layers],
                              normalize_states(states, model.input_mean, model.input_range))
    np.testing.assert_allclose(folded, _torch_values(network, states), atol=2e-5)


def test_a_periodic_network_of_two_kinds_round_trips_and_mixes_per_intruder(tmp_path):
    model = EncounterModel()
    space = output_space("coherent")
    network = _network(model, n_kinds=2)
    path = save_weights(tmp_path / "kinds.pt", network, model.config, outputs=space.metadata())
    policy = QNetworkPolicy.from_file(path)
    assert policy.network.periodic_inputs == (THETA, PSI) and policy.network.n_kinds == 2
    assert policy.kind_belief is not None and policy.kind_belief.config.prior_straight == 0.3
    states = model.random_states(600, np.random.default_rng(3))
    both = _torch_values(network, states)
    for n in (600, 7):  # the torch path (large batches) and the numpy one (an advisory cycle)
        s = states[:n]
        np.testing.assert_allclose(policy.values(s, kind_share=np.ones(n)), both[:n, :NUM_MODES], atol=2e-5)
        np.testing.assert_allclose(policy.values(s, kind_share=np.zeros(n)), both[:n, NUM_MODES:], atol=2e-5)
        share = np.linspace(0.05, 0.95, n)
        mixed = share[:, None] * both[:n, :NUM_MODES] + (1 - share[:, None]) * both[:n, NUM_MODES:]
        np.testing.assert_allclose(policy.values(s, kind_share=share), mixed, atol=2e-5)
        np.testing.assert_allclose(policy.values(s), 0.3 * both[:n, :NUM_MODES] + 0.7 * both[:n, NUM_MODES:],
                                   atol=2e-5)
    rows = states[:5].tolist()
    np.testing.assert_allclose(policy.values_of_rows(rows, None, [1.0] * 5), both[:5, :NUM_MODES], atol=2e-5)
    # the advisor's fused decision of several intruders reads each one's share
    advisor = Advisor(policy)
    near = states[:3].copy()
    near[:, 0] = [400.0, 900.0, 1500.0]
    for shares in ([0.05] * 3, [0.95] * 3, [0.05, 0.5, 0.95]):
        code, _, q = advisor.decide_fused(near, INITIAL_MODE, kind_share=np.array(shares))
        values = policy.values(near, kind_share=np.array(shares))
        _, _, q_rows = Advisor(_Fixed(values, policy)).decide_fused(near, INITIAL_MODE)
        np.testing.assert_allclose(q, q_rows, atol=1e-9)


class _Fixed:
    """A policy that answers given values (row by row), to check the advisor's fusion of them."""

    def __init__(self, values, like):
        self._values, self.output_space, self.model_config, self.name = values, like.output_space, like.model_config, "fixed"

    def values(self, states, tau_s=None):
        return self._values[:len(states)]


def test_exports_of_a_periodic_network_of_two_kinds_mix_by_the_belief_or_at_the_prior(tmp_path):
    import onnxruntime as ort

    model = EncounterModel()
    space = output_space("coherent")
    network = _network(model, n_kinds=2)
    policy = QNetworkPolicy(network, model.config, "kinds", {}, space)
    states = model.random_states(800, np.random.default_rng(4))
    states[:40, THETA] = np.pi * np.where(np.arange(40) % 2, 1.0, -1.0)  # on the seam
    onnx_path = export_onnx(network, tmp_path / "k.onnx", space=space, coc_margin=0.0,
                            range_max_m=model.config.range_max_m)
    sess = ort.InferenceSession(str(onnx_path), providers=["CPUExecutionProvider"])
    assert [i.name for i in sess.get_inputs()] == ["state", "straight_belief", "prev_advisory", "last_sense"]
    advisor = Advisor(policy, 0.0)
    share = np.random.default_rng(5).uniform(0.05, 0.95, 800)
    q, advisory = sess.run(["q_values", "advisory"], {"state": states.astype(np.float32),
                                                      "straight_belief": share.astype(np.float32),
                                                      "prev_advisory": np.full(800, 5, dtype=np.int64),
                                                      "last_sense": np.zeros(800, dtype=np.int64)})
    codes, _, q_ref = advisor.decide(states, INITIAL_MODE, kind_share=share)
    np.testing.assert_allclose(q, q_ref, atol=2e-5)
    assert (advisory == codes).mean() > 0.999
    assert np.abs(advisor.decide(states, INITIAL_MODE)[2] - q_ref).max() > 1e-3  # the belief moves Q
    # the NNet file (one output set per mode) is the prior's mixture
    nnet = export_nnet(network, tmp_path / "k.nnet", model.state_low, model.state_high, space=space, mode=INITIAL_MODE)
    np.testing.assert_allclose(NNetModel(nnet).evaluate(states),
                               Advisor(policy, 0.0, reversal_margin=0.0).q_values(states, INITIAL_MODE), atol=2e-5)


def test_a_weights_file_with_an_unknown_periodic_input_is_refused(tmp_path):
    model = EncounterModel()
    path = save_weights(tmp_path / "w.pt", _network(model), model.config, outputs=output_space("coherent").metadata())
    payload = torch.load(path, weights_only=True)
    payload["architecture"]["periodic_inputs"] = ["range_m"]
    torch.save(payload, tmp_path / "bad.pt")
    with pytest.raises(WeightsFileError, match="range_m"):
        load_policy_file(tmp_path / "bad.pt")


def test_a_network_of_kinds_needs_its_prior():
    model = EncounterModel()
    with pytest.raises(ValueError, match="prior"):
        QNetwork([8], model.state_mean, model.state_range, 2 * NUM_MODES, n_kinds=2)
    with pytest.raises(ValueError, match="kinds"):
        QNetwork([8], model.state_mean, model.state_range, 7, n_kinds=2, kind_prior=0.3)


def test_beside_envelope_bands_a_network_of_kinds_mixes_its_own_intruders_only(tmp_path):
    """The shipped bands beside a network of two kinds (on the shipped network's model): an
    intruder of the main band is mixed by its belief, one of another band gets that band's
    values whatever its belief."""
    from acas_dqn_ros.core.policy import default_weights_path, envelope_band_paths, with_bands

    shipped = QNetworkPolicy.from_file(default_weights_path())
    model = EncounterModel(shipped.model_config)
    network = _network(model, n_kinds=2)
    path = save_weights(tmp_path / "kinds.pt", network, model.config, outputs=shipped.output_space.metadata())
    kinds = QNetworkPolicy.from_file(path)
    banded = with_bands(kinds, envelope_band_paths("coherent"))
    assert banded.kind_belief is kinds.kind_belief
    states = model.random_states(300, np.random.default_rng(6))
    states[150:, 4] = np.random.default_rng(7).uniform(0.5, 9.0, 150)  # the slow band's intruders
    for share in (0.05, 0.95):
        shares = np.full(300, share)
        q_banded = Advisor(banded).q_values(states, INITIAL_MODE, None, shares)
        np.testing.assert_allclose(q_banded[:150], Advisor(kinds).q_values(states[:150], INITIAL_MODE, None, shares[:150]),
                                   atol=1e-9)
        np.testing.assert_allclose(q_banded[150:], Advisor(banded).q_values(states[150:], INITIAL_MODE), atol=1e-9)
    # the node's path (a few rows, each band asked for its own) reads each row's belief too
    few = states[[0, 1, 160]].copy()
    few[:, 0] = [500.0, 900.0, 400.0]
    for shares in ([0.05, 0.05, 0.05], [0.95, 0.05, 0.95]):
        code, _, q = Advisor(banded).decide_fused(few, INITIAL_MODE, kind_share=np.array(shares))
        values = banded.values(few, None, kind_share=np.array(shares))
        _, _, q_ref = Advisor(_Fixed(values, banded)).decide_fused(few, INITIAL_MODE)
        np.testing.assert_allclose(q, q_ref, atol=1e-6)
    with pytest.raises(WeightsFileError, match="only the main policy can"):
        with_bands(load_policy_file(envelope_band_paths("coherent")[0]), [path])


def test_the_belief_of_a_network_of_kinds_is_changed_in_place_bands_included(tmp_path):
    """with_kind_belief re-makes the belief with the given settings (acas-eval
    --kind-switch-prob): on the policy, on the main band of a banded one, and the advisor reads
    it; a policy without a belief over the kind is refused."""
    from acas_dqn_ros.core.policy import default_weights_path, envelope_band_paths, with_bands, with_kind_belief

    shipped = QNetworkPolicy.from_file(default_weights_path())
    model = EncounterModel(shipped.model_config)
    path = save_weights(tmp_path / "kinds.pt", _network(model, n_kinds=2), model.config,
                        outputs=shipped.output_space.metadata())
    banded = with_bands(QNetworkPolicy.from_file(path), envelope_band_paths("coherent"))
    advisor = Advisor(banded)
    assert with_kind_belief(banded, switch_prob=0.2) is banded
    assert advisor.kind_belief.config.switch_prob == 0.2 and advisor.kind_belief.config.prior_straight == 0.3
    assert banded.bands[[b.name for b in banded.bands].index("kinds")].kind_belief is banded.kind_belief
    # the new switch bounds the belief: a long straight track stays at 1 - 0.2
    assert advisor.kind_belief.after_periods(np.zeros((1, 20)), np.array([15.0]))[0] == pytest.approx(0.8)
    from acas_dqn_ros.core.policy import _weights_dir

    one_kind = QNetworkPolicy.from_file(_weights_dir() / "acas_dqn_coherent_qlearning.pt")
    with pytest.raises(ValueError, match="not a policy over the intruder's kind"):
        with_kind_belief(one_kind, switch_prob=0.2)
    with pytest.raises(ValueError, match="switch_prob"):
        with_kind_belief(banded, switch_prob=0.7)
