"""acas-verify on networks that read the closest-approach inputs: the verifier bounds them
over each box (VerifiablePolicy.lift), proves what holds only through them, finds real
counterexamples, and never calls proven a box that a dense sample breaks."""
from __future__ import annotations

import numpy as np
import torch
from acas_dqn_ros.core.actions import COC, STRAIGHT
from acas_dqn_ros.core.advisor import Advisor
from acas_dqn_ros.core.config import EncounterModelConfig
from acas_dqn_ros.core.model import EncounterModel
from acas_dqn_ros.core.network import QNetwork
from acas_dqn_ros.core.policy import QNetworkPolicy
from acas_trainer.properties import Property, VerifiablePolicy
from acas_trainer.verify import VerifyOptions
from acas_trainer.verify_cli import verify_property

from .random_boxes import check_random_boxes

NO_SAMPLING = VerifyOptions(time_limit_s=60.0, samples_per_box=0, root_samples=0, milp_max_unstable=50)
CLOSING_COLUMN = 5 + 2  # the MLP's input: five normalized states, then time, miss, closing speed


def closing_switch_network() -> QNetwork:
    """By hand: STRAIGHT while the pair closes, COC while it opens. Q(STRAIGHT) = the closing
    speed / 40 m/s (relu(c) - relu(-c) through two layers), Q(COC) = 0, every turn -1; it reads
    none of the five states themselves, only the computed closing speed."""
    model = EncounterModel(EncounterModelConfig())
    net = QNetwork([2, 2], model.state_mean, model.state_range, n_outputs=6, closest_approach=True)
    with torch.no_grad():
        for layer in net.linear_layers():
            layer.weight.zero_()
            layer.bias.zero_()
        first, second, out = net.linear_layers()
        first.weight[0, CLOSING_COLUMN], first.weight[1, CLOSING_COLUMN] = 1.0, -1.0
        second.weight[0, 0], second.weight[1, 1] = 1.0, 1.0
        out.weight[STRAIGHT, 0], out.weight[STRAIGHT, 1] = 1.0, -1.0
        out.bias[:] = -1.0
        out.bias[STRAIGHT], out.bias[COC] = 0.0, 0.0
    return net


def _policy(net) -> VerifiablePolicy:
    return VerifiablePolicy(Advisor(QNetworkPolicy(net, EncounterModelConfig(), name="hand"), coc_margin=0.0))


def _prop(box, claim) -> Property:
    return Property("p", "", {k: tuple(v) for k, v in box.items()}, claim)


def test_an_opening_pair_is_proven_coc_and_a_closing_one_gives_a_real_counterexample():
    policy = _policy(closing_switch_network())
    assert policy.network.input_dim == 8
    model = EncounterModel(EncounterModelConfig())
    low, high = model.state_low, model.state_high
    ahead_and_faster = {"range_m": [500, 2000], "theta_deg": [-17, 17], "psi_deg": [-11, 11],
                        "v_own_mps": [10, 12], "v_int_mps": [18, 20]}
    holds = verify_property(policy, _prop(ahead_and_faster, {"advisory_in": ["COC"]}), NO_SAMPLING, low, high)
    assert holds["verdict"] == "proven", holds
    # opening at the box's centre (60 deg), closing past 90 deg
    abeam_to_behind = dict(ahead_and_faster, theta_deg=[0, 120])
    fails = verify_property(policy, _prop(abeam_to_behind, {"advisory_in": ["COC"]}), NO_SAMPLING, low, high)
    assert fails["verdict"] == "counterexample", fails
    state = np.array(fails["counterexample"]["state_si"])
    assert np.degrees(state[1]) > 80.0
    codes, _ = policy.decide(state, 0)
    assert codes[0] == STRAIGHT


def test_no_box_a_dense_sample_breaks_is_called_proven_on_random_networks():
    """Random networks, random boxes: the claim "one of the advisories a sample of the box
    shows" is proven (some only after splits and MILPs on lifted boxes) and never contradicted
    by a second, independent sample; the same claim less its rarest advisory is never proven,
    and its counterexamples are real states of the box."""
    model = EncounterModel(EncounterModelConfig())
    policies = []
    for seed in range(6):
        torch.manual_seed(seed)
        policies.append(_policy(QNetwork([12, 12], model.state_mean, model.state_range, n_outputs=6,
                                         closest_approach=True)))
    counts = check_random_boxes(policies, np.random.default_rng(7), np.array([300.0, 0.4, 0.4, 2.0, 2.0]))
    assert counts["proven_after_splits"] >= 2 and counts["counterexamples"] >= 2, counts


def test_the_vnnlib_export_gives_the_computed_inputs_as_bounded_inputs(tmp_path):
    """The verification ONNX takes the three inputs after the states (SI); each .vnnlib bounds
    them over its box, and on states of the box with their real inputs the ONNX's outputs and
    the file's violation are the policy's."""
    import onnxruntime as ort
    from acas_dqn_ros.core.network import closest_approach_inputs
    from acas_dqn_ros.core.network import CLOSEST_APPROACH_SCALES
    from acas_trainer.vnnlib import case_holds, export_properties, parse_vnnlib

    model = EncounterModel(EncounterModelConfig())
    torch.manual_seed(3)
    policy = _policy(QNetwork([16, 16], model.state_mean, model.state_range, n_outputs=6, closest_approach=True))
    box = {"range_m": [300, 1500], "theta_deg": [150, 180], "psi_deg": [-30, 30], "v_own_mps": [10, 14],
           "v_int_mps": [14, 20]}
    prop = _prop(box, {"advisory_not_in": ["LEFT_20"]})
    written = export_properties([prop], policy, tmp_path, model.state_low, model.state_high, stem="ca")
    session = ort.InferenceSession(str(written[0]))
    (lo, hi), = prop.raw_boxes(model.state_low, model.state_high)
    x_lo, x_hi, cases = parse_vnnlib((tmp_path / "p.vnnlib").read_text())
    assert len(x_lo) == 8
    np.testing.assert_allclose(x_lo[:5], lo, rtol=1e-12)
    states = np.random.default_rng(4).uniform(lo, hi, size=(300, 5))
    inputs = np.column_stack([states, closest_approach_inputs(states) * CLOSEST_APPROACH_SCALES])
    assert (inputs >= x_lo).all() and (inputs <= x_hi).all()
    y = np.vstack([session.run(None, {"state": row[None, :].astype(np.float32)})[0] for row in inputs])
    codes, q = policy.decide(states, 0)
    np.testing.assert_allclose(y, q, atol=2e-5)
    violation = np.zeros(len(states), dtype=bool)
    for case in cases:
        violation |= case_holds(case, y)
    clear = np.sort(q, axis=1)[:, -1] - np.sort(q, axis=1)[:, -2] > 1e-4
    np.testing.assert_array_equal(violation[clear], prop.violated(codes, q)[clear])
