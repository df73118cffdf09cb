"""The paper's equations (3)-(8) and reward (II.C) on hand-checked cases."""
import math

import numpy as np
import pytest
from acas_dqn_ros.core.actions import ACTION_NAMES, COC, NUM_ACTIONS, STRAIGHT
from acas_dqn_ros.core.config import EncounterModelConfig
from acas_dqn_ros.core.model import EncounterModel, relative_state, segment_min_distance, wrap_angle

A = {name: i for i, name in enumerate(ACTION_NAMES)}


def step(model, state, action, z=(0.0, 0.0, 0.0)):
    nxt, reward, r_sep, terminal = model.transition(np.array(state, float), action, *z)
    return nxt, float(reward), float(r_sep), bool(terminal)


def test_action_table_is_the_papers():
    assert ACTION_NAMES == ("RIGHT_20", "RIGHT_10", "STRAIGHT", "LEFT_10", "LEFT_20", "COC")
    assert NUM_ACTIONS == 6 and COC == 5 and STRAIGHT == 2


def test_head_on_straight_step_by_hand():
    model = EncounterModel()
    nxt, reward, r_sep, terminal = step(model, [1000.0, 0.0, math.pi, 10.0, 10.0], A["STRAIGHT"])
    # x1 = 1000 + (10 cos(pi) - 10) * 5 = 900, y1 = 10 sin(pi) * 5 = 0
    assert nxt[0] == pytest.approx(900.0)
    assert abs(nxt[1]) < 1e-9
    assert abs(abs(nxt[2]) - math.pi) < 1e-9
    assert r_sep == pytest.approx(900.0)
    expected = -1.0 / (1.0 + math.exp((900.0 - 500.0) / 100.0)) - 0.03
    assert reward == pytest.approx(expected)
    assert not terminal


def test_bank_turns_the_frame_by_equation_5():
    model = EncounterModel()
    # Intruder 1000 m dead ahead, same heading and speed: relative position unchanged by (3)-(4).
    nxt, reward, _, _ = step(model, [1000.0, 0.0, 0.0, 10.0, 10.0], A["LEFT_20"])
    dpsi = -9.81 * math.tan(math.radians(20.0)) / 10.0 * 5.0
    assert dpsi == pytest.approx(-1.78526, abs=1e-4)
    assert nxt[0] == pytest.approx(1000.0)
    assert nxt[1] == pytest.approx(dpsi)  # (7): bearing rotates by dpsi
    assert nxt[2] == pytest.approx(dpsi)  # (8)
    # positive bank is a left turn: the intruder that was ahead now lies to the right (theta < 0)
    assert nxt[1] < 0
    assert reward == pytest.approx(-1 / (1 + math.exp(5.0)) - 0.0002 * 400 - 0.03)


def test_right_bank_mirrors_left_bank():
    model = EncounterModel()
    left, *_ = step(model, [800.0, 0.3, 2.0, 14.0, 12.0], A["LEFT_10"])
    right, *_ = step(model, [800.0, -0.3, -2.0, 14.0, 12.0], A["RIGHT_10"])
    np.testing.assert_allclose(left[:3] * [1, -1, -1], right[:3], atol=1e-12)


def test_minimum_separation_inside_the_step():
    model = EncounterModel()
    # Intruder at (60, 50) closing head-on at 20 m/s: it passes x = 0 mid-step, 50 m abeam.
    state = [math.hypot(60, 50), math.atan2(50, 60), math.pi, 10.0, 10.0]
    nxt, reward, r_sep, _ = step(model, state, COC)
    assert nxt[0] == pytest.approx(math.hypot(40, 50))
    assert r_sep == pytest.approx(50.0)
    assert r_sep < min(state[0], nxt[0])
    assert reward == pytest.approx(-1 / (1 + math.exp((50 - 500) / 100)))


def test_segment_distance_endpoints_and_interior():
    assert segment_min_distance(3.0, 4.0, 0.0, 0.0) == pytest.approx(5.0)
    assert segment_min_distance(-5.0, 1.0, 10.0, 0.0) == pytest.approx(1.0)
    assert segment_min_distance(2.0, 0.0, 3.0, 0.0) == pytest.approx(2.0)  # moving away: start is closest


def test_reward_components():
    model = EncounterModel()
    assert model.separation_reward(500.0) == pytest.approx(-0.5)
    assert model.separation_reward(0.0) == pytest.approx(-1 / (1 + math.exp(-5)))
    np.testing.assert_allclose(model.action_reward(np.arange(6)),
                               [-0.08 - 0.03, -0.02 - 0.03, -0.03, -0.02 - 0.03, -0.08 - 0.03, 0.0])


def test_reward_is_configuration():
    model = EncounterModel(EncounterModelConfig(r_min_m=400.0, smoothing_c_m=50.0, alert_penalty=0.1))
    assert model.separation_reward(400.0) == pytest.approx(-0.5)
    assert model.separation_reward(450.0) == pytest.approx(-1 / (1 + math.e))
    assert model.action_reward(np.array([STRAIGHT]))[0] == pytest.approx(-0.1)


def test_angle_wrap():
    np.testing.assert_allclose(wrap_angle(np.array([math.pi + 0.1, -math.pi - 0.1, 3 * math.pi, 0.5])),
                               [-math.pi + 0.1, math.pi - 0.1, -math.pi, 0.5], atol=1e-12)
    model = EncounterModel()
    # An intruder behind-left (theta near +pi) drifting left crosses to theta near -pi, wrapped.
    nxt, *_ = step(model, [500.0, math.pi - 0.01, math.pi / 2, 10.0, 10.0], COC)
    assert -math.pi <= nxt[1] < math.pi and -math.pi <= nxt[2] < math.pi


def test_terminal_past_range_and_speed_clip():
    model = EncounterModel()
    nxt, _, _, terminal = step(model, [2990.0, 0.0, 0.0, 10.0, 20.0], COC, (0.0, -10.0, 10.0))
    assert terminal and nxt[0] > 3000.0
    assert nxt[3] == 10.0 and nxt[4] == 20.0


def test_batch_equals_loop():
    model = EncounterModel()
    rng = np.random.default_rng(3)
    states = model.random_states(64, rng)
    actions = rng.integers(0, 6, 64)
    z = rng.standard_normal((3, 64))
    batch = model.transition(states, actions, *z)
    for i in range(64):
        single = model.transition(states[i], actions[i], z[0, i], z[1, i], z[2, i])
        for b, s in zip(batch, single):
            np.testing.assert_allclose(b[i], s, rtol=1e-12, atol=1e-12)


def test_successors_shape_and_noise_statistics():
    model = EncounterModel()
    rng = np.random.default_rng(0)
    n, k = 4000, 16
    states = np.tile([[1500.0, 0.5, 1.0, 15.0, 15.0]], (n, 1))
    for action, sigma in ((A["LEFT_10"], 4.0), (COC, 10.0)):
        nxt, rewards, terminal = model.sample_successors(states, np.full(n, action), k, rng)
        assert nxt.shape == (n, k, 5) and rewards.shape == (n, k) and terminal.shape == (n, k)
        # Recover the true bank from the heading change (5) and check its distribution.
        dpsi = wrap_angle(nxt[..., 2] - 1.0)
        bank = np.degrees(np.arctan(-dpsi * 15.0 / (9.81 * 5.0)))
        mean = 10.0 if action == A["LEFT_10"] else 0.0
        assert bank.mean() == pytest.approx(mean, abs=0.1)
        assert bank.std() == pytest.approx(sigma, rel=0.03)
        v = nxt[..., 3]
        assert v.std() == pytest.approx(2.0, rel=0.05)


def test_relative_state_from_world():
    # Ownship at origin heading north (pi/2), intruder 100 m east heading west.
    s = relative_state([0.0, 0.0], math.pi / 2, 12.0, [100.0, 0.0], math.pi, 15.0)
    np.testing.assert_allclose(s, [100.0, -math.pi / 2, math.pi / 2, 12.0, 15.0], atol=1e-12)


def test_normalization_mean_zero_range_one():
    model = EncounterModel()
    lo = model.normalize(model.state_low)
    hi = model.normalize(model.state_high)
    np.testing.assert_allclose(hi - lo, np.ones(5))
    np.testing.assert_allclose((hi + lo) / 2, np.zeros(5), atol=1e-12)


def test_bad_model_config_is_rejected():
    with pytest.raises(ValueError, match="own_speed_max_mps"):
        EncounterModelConfig(own_speed_min_mps=20.0, own_speed_max_mps=10.0)
    with pytest.raises(ValueError, match="intruder_speed_min_mps"):
        EncounterModelConfig(intruder_speed_min_mps=-1.0)
    with pytest.raises(ValueError, match="legacy name"):
        EncounterModelConfig.from_dict({"speed_min_mps": 5.0, "own_speed_min_mps": 5.0})


def test_policy_files_of_one_speed_range_load_into_separate_limits():
    legacy = EncounterModelConfig.from_dict({"speed_min_mps": 12.0, "speed_max_mps": 25.0, "vertical_rate_max_mps": 4.0})
    assert legacy.own_speed_range_mps == legacy.intruder_speed_range_mps == (12.0, 25.0)
    assert legacy.own_vertical_rate_max_mps == legacy.intruder_vertical_rate_max_mps == 4.0
    wide = EncounterModelConfig(intruder_speed_min_mps=0.0, intruder_speed_max_mps=80.0, range_max_m=6600.0)
    assert wide.accepted_speed_range("intruder", 2.0) == (0.0, 82.0)
    assert wide.accepted_speed_range("ownship", 2.0) == (8.0, 22.0)
    assert wide.look_ahead_s == pytest.approx(66.0)
    model = EncounterModel(wide)
    hover = np.array([[1000.0, 0.0, np.pi, 15.0, 0.0]])
    nxt, _, _, _ = model.transition(hover, np.array([0]), 0.0, 0.0, -3.0, intruder_bank_deg=20.0)
    assert np.all(np.isfinite(nxt)) and nxt[0, 4] == 0.0  # a hovering intruder turns without a singularity
    with pytest.raises(ValueError, match="unknown"):
        EncounterModelConfig.from_dict({"r_min": 3})


def test_an_intruder_turn_rotates_psi_only_by_its_coordinated_turn():
    """The intruder's bank acts at the period's end as the ownship's does: range and bearing
    are those of the straight period, psi turns by g tan(bank) / v_int * dt (left positive)."""
    model = EncounterModel()
    state = np.array([1500.0, 0.7, -2.0, 12.0, 17.0])
    straight = model.transition(state, A["COC"], 0.3, 0.1, -0.2)
    for bank in (-20.0, 8.0):
        turned = model.transition(state, A["COC"], 0.3, 0.1, -0.2, bank)
        np.testing.assert_allclose(turned[0][[0, 1, 3, 4]], straight[0][[0, 1, 3, 4]], rtol=0, atol=1e-12)
        dpsi = 9.81 * math.tan(math.radians(bank)) / 17.0 * 5.0
        assert float(wrap_angle(turned[0][2] - straight[0][2] - dpsi)) == pytest.approx(0.0, abs=1e-12)
        assert float(turned[2]) == float(straight[2]) and float(turned[1]) == float(straight[1])


def test_the_intruder_bank_mixture_has_the_manoeuvre_models_moments():
    cfg = EncounterModelConfig(intruder_bank_noise_deg=6.0, intruder_turn_start_prob=0.2, intruder_turn_bank_deg=15.0,
                               intruder_turn_periods=3.0)
    model = EncounterModel(cfg)
    share = 0.2 * 3.0 / (0.2 * 3.0 + 1.0 - 0.2)
    assert cfg.intruder_turn_model.turn_share == pytest.approx(share)
    nodes, weights = model.intruder_bank_quadrature(3)
    assert len(nodes) == 9 and weights.sum() == pytest.approx(1.0)
    assert float(weights @ nodes) == pytest.approx(0.0, abs=1e-12)
    variance = 6.0 ** 2 + share * 15.0 ** 2
    assert float(weights @ nodes ** 2) == pytest.approx(variance)
    draws = model.sample_intruder_bank(np.random.default_rng(0), 400_000)
    assert float(np.var(draws)) == pytest.approx(variance, rel=0.02)
    assert float(np.mean(np.abs(draws) > 12.0)) == pytest.approx(share * 0.69 + (1 - share) * 0.046, abs=0.02)
    straight = EncounterModel()
    nodes, weights = straight.intruder_bank_quadrature(3)
    assert nodes.tolist() == [0.0] and weights.tolist() == [1.0]
    assert not straight.config.intruder_turns


def test_the_straight_intruder_draws_the_same_successors_as_before():
    """A model without intruder turns consumes the generator as the paper's sampler did, so
    the shipped presets train on the very same samples."""
    model = EncounterModel()
    states = model.random_states(7, np.random.default_rng(1))
    actions = np.arange(7) % NUM_ACTIONS
    nxt, rewards, terminal = model.sample_successors(states, actions, 4, np.random.default_rng(5))
    z = np.random.default_rng(5).standard_normal((3, 7, 4))
    want = model.transition(states[:, None, :], actions[:, None], z[0], z[1], z[2])
    np.testing.assert_array_equal(nxt, want[0])
    np.testing.assert_array_equal(rewards, want[1])


def test_the_nmac_penalty_is_pointed_at_the_nmac_distance():
    plain = EncounterModel()
    pointed = EncounterModel(EncounterModelConfig(nmac_penalty=4.0, nmac_smoothing_m=30.0))
    r = np.array([50.0, 152.4, 400.0, 1500.0])
    extra = pointed.separation_reward(r) - plain.separation_reward(r)
    np.testing.assert_allclose(extra, -4.0 / (1.0 + np.exp((r - 152.4) / 30.0)), rtol=1e-9, atol=1e-12)
    assert extra[1] == pytest.approx(-2.0) and extra[2] > -2e-3 and extra[3] > -1e-15
