"""The closest-approach inputs (time to CPA, miss, closing speed): their formulas against the
relative track flown out, their interval bounds, and a network that reads them agreeing
across the torch pass, the plain MLP every consumer reads, the policy's numpy path, the
weights file, the ONNX graph and the NNet file (the three after the states as inputs)."""
import numpy as np
import pytest
import torch

from acas_dqn_ros.core.actions import PSI, THETA
from acas_dqn_ros.core.advisor import INITIAL_MODE, NUM_MODES, Advisor, output_space
from acas_dqn_ros.core.config import EncounterModelConfig
from acas_dqn_ros.core.export import NNetModel, export_nnet, export_onnx
from acas_dqn_ros.core.model import EncounterModel
from acas_dqn_ros.core.network import (CLOSEST_APPROACH_INPUTS, CLOSEST_APPROACH_SCALES, RELATIVE_SPEED_FLOOR_SQ,
                                       QNetwork, closest_approach_bounds, closest_approach_inputs,
                                       closest_approach_raw, relu_mlp_forward)
from acas_dqn_ros.core.policy import QNetworkPolicy, load_policy_file
from acas_dqn_ros.core.weights_file import WeightsFileError, save_weights


def _relative_track(states):
    """Relative position and velocity in the ownship frame (x ahead, y left)."""
    r, theta, psi, v_own, v_int = (states[:, i] for i in range(5))
    p = np.stack([r * np.cos(theta), r * np.sin(theta)], axis=1)
    v = np.stack([v_int * np.cos(psi) - v_own, v_int * np.sin(psi)], axis=1)
    return p, v


def test_the_time_miss_and_closing_speed_are_the_straight_line_tracks():
    states = EncounterModel().random_states(400, np.random.default_rng(0))
    time_s, miss_m, closing_mps = closest_approach_raw(states)
    p, v = _relative_track(states)
    times = np.linspace(0.0, 2000.0, 200_001)  # flown out every 10 ms
    for i in range(len(states)):
        track = p[i] + times[:, None] * v[i]
        distance = np.hypot(track[:, 0], track[:, 1])
        k = int(np.argmin(distance))
        if k == 0:  # diverging
            assert time_s[i] == 0.0
        else:  # the time reached is the closest point flown (the distance's minimum is flat: no argmin)
            assert np.hypot(*(p[i] + time_s[i] * v[i])) <= distance[k] + 1e-3
            assert time_s[i] == pytest.approx(times[k], rel=1e-3, abs=0.05)
        if 0 < k < len(times) - 1:  # converging: the miss is the distance of closest approach
            speed_sq = float(v[i] @ v[i])  # (shrunk by the speed floor where the pair is nearly one velocity)
            floor = np.sqrt(speed_sq / (speed_sq + RELATIVE_SPEED_FLOOR_SQ))
            assert abs(miss_m[i]) == pytest.approx(distance[k] * floor, abs=0.5)
        # its sign is the line of sight's turn: positive counter-clockwise (to the left)
        step = 1e-3
        ahead, before = p[i] + step * v[i], p[i] - step * v[i]
        bearing_rate = np.angle(complex(*ahead) / complex(*before)) / (2 * step)
        if abs(miss_m[i]) > 1.0 and abs(bearing_rate) > 1e-6:
            assert np.sign(miss_m[i]) == np.sign(bearing_rate)
        # closing speed: minus the range rate now
        rate = (np.hypot(*ahead) - np.hypot(*before)) / (2 * step)
        assert closing_mps[i] == pytest.approx(-rate, abs=1e-4)


def test_the_inputs_are_clipped_and_scaled_and_finite_for_equal_velocities():
    states = np.array([[500.0, np.pi, 0.0, 15.0, 15.0],  # behind, same velocity: never closer
                       [500.0, np.pi, 0.0, 10.0, 20.0],  # overtaking at 10 m/s: 50 s, no miss
                       [5000.0, 0.0, np.pi, 1.0, 1.0]])  # far head-on and slow: the time is clipped
    inputs = closest_approach_inputs(states)
    assert np.isfinite(inputs).all()
    assert inputs[0, 0] == 0.0 and inputs[0, 2] == 0.0
    scales = [spec["scale"] for spec in CLOSEST_APPROACH_INPUTS]
    np.testing.assert_allclose(inputs[1] * scales, [50.0, 0.0, 10.0], atol=1e-3)  # the floor: 50 x 100 / 100.001
    assert inputs[2, 0] * scales[0] == CLOSEST_APPROACH_INPUTS[0]["clip"][1]
    torch_inputs = closest_approach_inputs(torch.as_tensor(states))
    np.testing.assert_allclose(torch_inputs.numpy(), inputs, atol=1e-9)


def test_the_bounds_hold_every_state_of_a_box_and_tighten_as_it_shrinks():
    rng = np.random.default_rng(1)
    model = EncounterModel()
    widths = []
    for scale in (1.0, 0.1, 0.01):
        total = 0.0
        for _ in range(300):
            centre = model.random_states(1, rng)[0]
            half = scale * rng.uniform(0.1, 1.0, 5) * np.array([1000.0, 1.5, 1.5, 5.0, 5.0])
            lo, hi = centre - half, centre + half
            lo[[0, 3, 4]] = np.maximum(lo[[0, 3, 4]], 0.0)
            inside = closest_approach_inputs(np.vstack([rng.uniform(lo, hi, (300, 5)), lo, hi]))
            b_lo, b_hi = closest_approach_bounds(lo, hi)
            assert (inside >= b_lo).all() and (inside <= b_hi).all()
            total += float((b_hi - b_lo).sum())
        widths.append(total)
    assert widths[0] > 3 * widths[1] > 9 * widths[2]


def _network(model, closest_approach=True, n_kinds=1, seed=0):
    torch.manual_seed(seed)
    return QNetwork([24, 24], model.input_mean, model.input_range, NUM_MODES * n_kinds, model.input_dim, (THETA, PSI),
                    n_kinds, 0.3 if n_kinds == 2 else None, closest_approach=closest_approach)


def _torch_values(network, states):
    with torch.no_grad():
        return network(torch.as_tensor(states, dtype=torch.float32)).double().numpy()


@pytest.mark.parametrize("n_kinds", [1, 2])
def test_a_network_that_reads_them_is_one_function_on_every_path(tmp_path, n_kinds):
    import onnxruntime as ort

    model = EncounterModel(EncounterModelConfig(tau_max_s=40.0))
    space = output_space("coherent")
    network = _network(model, n_kinds=n_kinds)
    rng = np.random.default_rng(3)
    states = model.random_states(600, rng)
    states[:30, THETA], states[:30, PSI] = np.pi, 0.0  # directly behind, same heading
    tau = rng.uniform(0.0, 40.0, 600)
    raw = np.column_stack([states, tau])
    outputs = _torch_values(network, raw)
    assert not np.allclose(outputs, _torch_values(_network(model, False, n_kinds), raw), atol=1e-2)
    layers = network.relu_mlp_layers(keep_kinds=True)
    assert layers[0][0].shape[1] == network.mlp_input_dim == model.input_dim + 3
    np.testing.assert_allclose(relu_mlp_forward([w for w, _ in layers], [b for _, b in layers], network.mlp_inputs(raw)),
                               outputs, atol=2e-5)
    path = save_weights(tmp_path / "w.pt", network, model.config, outputs=space.metadata())
    meta = torch.load(path, map_location="cpu", weights_only=True)
    assert meta["architecture"]["closest_approach_inputs"] == [dict(s) for s in CLOSEST_APPROACH_INPUTS]
    policy = QNetworkPolicy.from_file(path)
    assert policy.network.closest_approach
    for n in (600, 7):  # the torch path and the numpy one of an advisory cycle
        share = None if n_kinds == 1 else np.full(n, 1.0)
        np.testing.assert_allclose(policy.values(states[:n], tau[:n], kind_share=share), outputs[:n, :NUM_MODES],
                                   atol=2e-5)
    # the ONNX graph computes the inputs from the raw state (altitude columns: co-altitude rows)
    onnx_path = export_onnx(network, tmp_path / "w.onnx", space=space, coc_margin=0.0,
                            range_max_m=model.config.range_max_m, vertical=(model.config.vertical_threshold_m, 40.0))
    sess = ort.InferenceSession(str(onnx_path), providers=["CPUExecutionProvider"])
    state8 = np.column_stack([states, np.zeros(600), np.zeros(600), np.zeros(600)]).astype(np.float32)
    feeds = {"state": state8, "prev_advisory": np.full(600, 5, dtype=np.int64), "last_sense": np.zeros(600, dtype=np.int64)}
    if n_kinds == 2:
        feeds["straight_belief"] = np.full(600, 0.3, dtype=np.float32)
    q, advisory = sess.run(["q_values", "advisory"], feeds)
    advisor = Advisor(policy, 0.0, reversal_margin=0.0)
    codes, _, q_ref = advisor.decide(states, INITIAL_MODE, np.zeros(600))
    np.testing.assert_allclose(q, q_ref, atol=5e-5)
    assert (advisory == codes).mean() > 0.99
    # the NNet file: the MLP over the states (tau included) and the three inputs after them, in SI
    low, high = np.append(model.state_low, 0.0), np.append(model.state_high, 40.0)
    nnet = NNetModel(export_nnet(network, tmp_path / "w.nnet", low, high, space=space, mode=INITIAL_MODE))
    assert nnet.n_inputs == 9 and nnet.closest_approach
    expected = advisor.q_values(states, INITIAL_MODE, tau)
    np.testing.assert_allclose(nnet.evaluate(raw), expected, atol=2e-5)
    given = np.column_stack([raw, closest_approach_inputs(raw) * CLOSEST_APPROACH_SCALES])
    assert (given[:, 6:] >= nnet.input_min[6:]).all() and (given[:, 6:] <= nnet.input_max[6:]).all()
    np.testing.assert_allclose(nnet.evaluate(given), expected, atol=2e-5)


def test_a_file_whose_closest_approach_inputs_differ_from_this_codes_is_refused(tmp_path):
    model = EncounterModel()
    path = save_weights(tmp_path / "w.pt", _network(model), model.config, outputs=output_space("coherent").metadata())
    payload = torch.load(path, weights_only=True)
    payload["architecture"]["closest_approach_inputs"][0]["scale"] = 30.0
    torch.save(payload, tmp_path / "bad.pt")
    with pytest.raises(WeightsFileError, match="closest-approach inputs"):
        load_policy_file(tmp_path / "bad.pt")
    # a file of before (no such record) loads as a network without them
    payload["architecture"].pop("closest_approach_inputs")
    torch.save(payload, tmp_path / "old.pt")
    with pytest.raises(WeightsFileError, match="tensors do not fit"):  # its first layer is 3 inputs wider
        load_policy_file(tmp_path / "old.pt")
