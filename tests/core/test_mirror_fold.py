"""The miss fold (core.network): a folded network's MLP answers the states whose straight-line
miss is >= 0, the rest through their mirror image. Its policy is mirror-symmetric by
construction, one function on every path (torch, the policy's numpy paths, the weights file,
the ONNX graph), and its NNet file is the side's MLP with the fold stated."""
import numpy as np
import pytest
import torch

from acas_dqn_ros.core.actions import MIRROR_ACTION, PSI, THETA
from acas_dqn_ros.core.advisor import INITIAL_MODE, MIRROR_MODE, MODES, NUM_MODES, Advisor, output_space
from acas_dqn_ros.core.config import EncounterModelConfig
from acas_dqn_ros.core.export import NNetModel, export_nnet, export_onnx
from acas_dqn_ros.core.model import EncounterModel
from acas_dqn_ros.core.network import QNetwork, closest_approach_raw, fold_states, mirror_fold_rows
from acas_dqn_ros.core.policy import QNetworkPolicy
from acas_dqn_ros.core.weights_file import WeightsFileError, save_weights


def _folded(n_kinds=1, seed=0, **kw):
    model = EncounterModel(EncounterModelConfig())
    torch.manual_seed(seed)
    net = QNetwork([24, 24], model.state_mean, model.state_range, n_outputs=NUM_MODES * n_kinds,
                   periodic_inputs=(1, 2), n_kinds=n_kinds, kind_prior=0.3 if n_kinds == 2 else None,
                   mirror_fold="miss", output_mirror=MIRROR_MODE, **kw)
    return QNetworkPolicy(net, EncounterModelConfig(), "folded", space=output_space("coherent")), model


def _mirror(states):
    out = np.array(states, dtype=np.float64, copy=True)
    out[:, THETA] *= -1.0
    out[:, PSI] *= -1.0
    return out


def test_the_mode_mirror_swaps_left_and_right():
    for mode, (advisory, sense) in enumerate(MODES):
        assert MODES[MIRROR_MODE[mode]] == (MIRROR_ACTION[advisory], -sense)
    assert (MIRROR_MODE[MIRROR_MODE] == np.arange(NUM_MODES)).all()


def test_fold_states_leaves_every_miss_non_negative_and_mirrors_only_the_negative_ones():
    states = EncounterModel().random_states(5000, np.random.default_rng(0))
    miss = closest_approach_raw(states)[1]
    folded = fold_states(states.copy())
    assert (closest_approach_raw(folded)[1] >= 0).all()
    np.testing.assert_array_equal(folded[miss >= 0], states[miss >= 0])
    np.testing.assert_array_equal(folded[miss < 0], _mirror(states[miss < 0]))
    np.testing.assert_array_equal(mirror_fold_rows(states), miss < 0)


@pytest.mark.parametrize("n_kinds", [1, 2])
def test_a_folded_policy_is_mirror_symmetric_and_its_side_is_the_mlp(n_kinds):
    policy, model = _folded(n_kinds)
    states = model.random_states(3000, np.random.default_rng(1))
    share = np.random.default_rng(2).uniform(0.05, 0.95, len(states))
    values = policy.values(states, kind_share=share)
    mirrored = policy.values(_mirror(states), kind_share=share)
    np.testing.assert_array_equal(mirrored, values[:, MIRROR_MODE])  # exact: one MLP evaluation per pair
    side = ~mirror_fold_rows(states)
    with torch.no_grad():
        mlp = policy.network.side_forward(torch.as_tensor(states[side], dtype=torch.float32)).double().numpy()
    np.testing.assert_allclose(values[side], policy._mix(mlp, share[side]), atol=1e-5)
    # an unfolded network of the same weights is not symmetric, so the test can tell
    plain = QNetworkPolicy(QNetwork([24, 24], model.state_mean, model.state_range, n_outputs=NUM_MODES * n_kinds,
                                    periodic_inputs=(1, 2), n_kinds=n_kinds, kind_prior=policy.network.kind_prior),
                           EncounterModelConfig(), space=output_space("coherent"))
    plain.network.load_state_dict(policy.network.state_dict())
    assert np.abs(plain.values(_mirror(states)) - plain.values(states)[:, MIRROR_MODE]).max() > 1e-2


def test_every_path_is_one_function(tmp_path):
    """torch forward, the small-batch rows path, a weights file read back and the ONNX graph."""
    import onnxruntime as ort

    policy, model = _folded(2)
    states = model.random_states(500, np.random.default_rng(3))
    miss = closest_approach_raw(states)[1]
    states = states[np.abs(miss) > 1.0]  # the side is decided in float32 by torch and ONNX
    share = np.random.default_rng(4).uniform(0.05, 0.95, len(states))
    values = policy.values(states, kind_share=share)
    with torch.no_grad():
        torch_out = policy.network(torch.as_tensor(states, dtype=torch.float32)).double().numpy()
    np.testing.assert_allclose(policy._mix(torch_out, share), values, atol=1e-5)
    rows = policy.values_of_rows(states[:20].tolist(), None, share[:20].tolist())
    np.testing.assert_allclose(rows, values[:20], atol=1e-5)
    path = save_weights(tmp_path / "w.pt", policy.network, EncounterModelConfig(), outputs=policy.output_space.metadata())
    again = QNetworkPolicy.from_file(path)
    assert again.network.mirror_fold == "miss"
    np.testing.assert_array_equal(again.values(states, kind_share=share), values)
    onnx_path = export_onnx(policy.network, tmp_path / "w.onnx", space=policy.output_space, reversal_margin=0.25)
    session = ort.InferenceSession(str(onnx_path))
    modes = np.random.default_rng(5).integers(0, NUM_MODES, len(states))
    prev = np.array([MODES[m][0] for m in modes], dtype=np.int64)
    sense = np.array([MODES[m][1] for m in modes], dtype=np.int64)
    q, advisory = session.run(None, {"state": states.astype(np.float32), "prev_advisory": prev, "last_sense": sense,
                                     "straight_belief": share.astype(np.float32)})
    advisor = Advisor(policy, coc_margin=0.0, reversal_margin=0.25)
    codes, _, q_policy = advisor.decide(states, modes, kind_share=share)
    np.testing.assert_allclose(q, q_policy, atol=2e-5)
    clear = np.sort(q_policy, axis=1)[:, -1] - np.sort(q_policy, axis=1)[:, -2] > 1e-4
    np.testing.assert_array_equal(advisory[clear], codes[clear])


def test_the_nnet_file_is_the_side_and_says_so(tmp_path):
    policy, model = _folded(1)
    space = policy.output_space
    path = export_nnet(policy.network, tmp_path / "w.nnet", model.state_low, model.state_high, space=space,
                       mode=INITIAL_MODE)
    assert "Folded by the sign of the straight-line miss" in path.read_text()
    states = model.random_states(2000, np.random.default_rng(6))
    side = ~mirror_fold_rows(states)
    q = space.q_from_values(policy.values(states), INITIAL_MODE)
    np.testing.assert_allclose(NNetModel(path).evaluate(states[side]), q[side], atol=1e-4)


def test_a_file_with_a_fold_this_code_does_not_know_or_a_wrong_mirror_is_refused(tmp_path):
    policy, _ = _folded(1)
    path = save_weights(tmp_path / "w.pt", policy.network, EncounterModelConfig(), outputs=policy.output_space.metadata())
    payload = torch.load(path, weights_only=True)
    payload["architecture"]["mirror_fold"] = {"by": "bearing", "output_mirror": [int(i) for i in MIRROR_MODE]}
    torch.save(payload, tmp_path / "unknown.pt")
    with pytest.raises(WeightsFileError, match="mirror fold"):
        QNetworkPolicy.from_file(tmp_path / "unknown.pt")
    payload["architecture"]["mirror_fold"] = {"by": "miss", "output_mirror": list(range(NUM_MODES))}
    torch.save(payload, tmp_path / "identity.pt")
    with pytest.raises(WeightsFileError, match="output mirror"):
        QNetworkPolicy.from_file(tmp_path / "identity.pt")
    with pytest.raises(ValueError, match="permutation"):
        QNetwork([4], np.zeros(5), np.ones(5), n_outputs=NUM_MODES, mirror_fold="miss", output_mirror=[0, 1])
