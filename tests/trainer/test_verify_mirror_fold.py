"""acas-verify on networks folded by the miss (core.network): a claim is proven on both sides'
MLP problems (the box, and its mirror image with the outputs mirrored), each kept to its side by
the miss's interval bounds; a counterexample on the mirrored side is a real state of the box,
and no box a dense sample breaks is called proven."""
from __future__ import annotations

import numpy as np
import torch
from acas_dqn_ros.core.actions import ACTION_NAMES, MIRROR_ACTION, NUM_ACTIONS
from acas_dqn_ros.core.advisor import Advisor
from acas_dqn_ros.core.config import EncounterModelConfig
from acas_dqn_ros.core.model import EncounterModel
from acas_dqn_ros.core.network import QNetwork, closest_approach_raw
from acas_dqn_ros.core.policy import QNetworkPolicy
from acas_trainer.properties import Property, VerifiablePolicy
from acas_trainer.verify import VerifyOptions
from acas_trainer.verify_cli import verify_property

from .random_boxes import check_random_boxes

NO_SAMPLING = VerifyOptions(time_limit_s=60.0, samples_per_box=0, root_samples=0, milp_max_unstable=50)
LEFT, RIGHT = ACTION_NAMES.index("LEFT_20"), ACTION_NAMES.index("RIGHT_20")


def _policy(net) -> VerifiablePolicy:
    return VerifiablePolicy(Advisor(QNetworkPolicy(net, EncounterModelConfig(), name="folded"), coc_margin=0.0))


def _prop(box, claim) -> Property:
    return Property("p", "", {k: tuple(v) for k, v in box.items()}, claim)


def always_left_network() -> QNetwork:
    """By hand: the MLP's Q is 1 for LEFT_20 and 0 for the rest everywhere, so the folded policy
    advises LEFT_20 where the miss is >= 0 and RIGHT_20 where it is negative."""
    model = EncounterModel(EncounterModelConfig())
    net = QNetwork([2], model.state_mean, model.state_range, n_outputs=NUM_ACTIONS, mirror_fold="miss",
                   output_mirror=MIRROR_ACTION)
    with torch.no_grad():
        for layer in net.linear_layers():
            layer.weight.zero_()
            layer.bias.zero_()
        net.linear_layers()[-1].bias[LEFT] = 1.0
    return net


def test_the_mirrored_side_is_proven_and_broken_where_it_answers():
    policy = _policy(always_left_network())
    model = EncounterModel(EncounterModelConfig())
    low, high = model.state_low, model.state_high
    # ahead on the left, head-on: the miss is positive over the whole box
    left = {"range_m": [500, 2000], "theta_deg": [20, 60], "psi_deg": [160, 180], "v_own_mps": [10, 20],
            "v_int_mps": [10, 20]}
    right = dict(left, theta_deg=[-60, -20], psi_deg=[-180, -160])
    states = np.random.default_rng(0).uniform([500, 0.35, 2.8, 10, 10], [2000, 1.05, np.pi, 20, 20], (2000, 5))
    assert (closest_approach_raw(states)[1] > 0).all()
    holds = verify_property(policy, _prop(left, {"advisory_not_in": ["RIGHT_20"]}), NO_SAMPLING, low, high)
    assert holds["verdict"] == "proven", holds
    fails = verify_property(policy, _prop(right, {"advisory_not_in": ["RIGHT_20"]}), NO_SAMPLING, low, high)
    assert fails["verdict"] == "counterexample", fails
    assert "mirrored side" in fails["counterexample"]["found_by"]
    state = np.array(fails["counterexample"]["state_si"])
    assert -np.radians(60) - 1e-9 <= state[1] <= -np.radians(20) + 1e-9  # a state of the box itself
    assert policy.decide(state, 0)[0][0] == RIGHT
    both = dict(left, theta_deg=[-60, 60], psi_deg=[-180, 180])
    either = verify_property(policy, _prop(both, {"advisory_in": ["LEFT_20", "RIGHT_20"]}), NO_SAMPLING, low, high)
    assert either["verdict"] == "proven", either


def test_no_box_a_dense_sample_breaks_is_called_proven_on_random_folded_networks():
    model = EncounterModel(EncounterModelConfig())
    policies = []
    for seed in range(5):
        torch.manual_seed(seed)
        policies.append(_policy(QNetwork([10, 10], model.state_mean, model.state_range, n_outputs=NUM_ACTIONS,
                                         mirror_fold="miss", output_mirror=MIRROR_ACTION)))
    counts = check_random_boxes(policies, np.random.default_rng(11), np.array([300.0, 0.5, 0.5, 2.0, 2.0]))
    assert counts["proven"] >= 3 and counts["counterexamples"] >= 3, counts


def test_the_vnnlib_export_writes_each_side(tmp_path):
    """A folded network's export has a second verification ONNX, the mirrored side's, and a
    .vnnlib per side; on the real states of a box each side's ONNX gives the policy's Q where
    that side answers."""
    import onnxruntime as ort
    from acas_trainer.vnnlib import export_properties

    model = EncounterModel(EncounterModelConfig())
    torch.manual_seed(2)
    policy = _policy(QNetwork([16, 16], model.state_mean, model.state_range, n_outputs=NUM_ACTIONS,
                              mirror_fold="miss", output_mirror=MIRROR_ACTION))
    box = {"range_m": [300, 1500], "theta_deg": [150, 180], "psi_deg": [-30, 30], "v_own_mps": [10, 14],
           "v_int_mps": [14, 20]}
    written = export_properties([_prop(box, {"advisory_not_in": ["LEFT_20"]})], policy, tmp_path,
                                model.state_low, model.state_high, stem="f")
    names = sorted(w.name for w in written)
    assert names == sorted(["f.verify.onnx", "f.verify.mirrored.onnx", "p.vnnlib", "p__mirrored.vnnlib",
                            "instances.csv"])
    assert "f.verify.mirrored.onnx,p__mirrored.vnnlib" in (tmp_path / "instances.csv").read_text()
    (lo, hi), = _prop(box, {"advisory_not_in": ["LEFT_20"]}).raw_boxes(model.state_low, model.state_high)
    states = np.random.default_rng(4).uniform(lo, hi, size=(400, 5))
    _, q = policy.decide(states, 0)
    negative = closest_approach_raw(states)[1] < 0
    assert 0 < negative.sum() < len(states)
    mirror = states * np.array([1, -1, -1, 1, 1])
    for onnx_name, inputs, rows in (("f.verify.onnx", states, ~negative), ("f.verify.mirrored.onnx", mirror, negative)):
        session = ort.InferenceSession(str(tmp_path / onnx_name))
        y = np.vstack([session.run(None, {"state": row[None, :].astype(np.float32)})[0] for row in inputs[rows]])
        np.testing.assert_allclose(y, q[rows], atol=2e-5)
