"""The world-frame motion the ROS nodes use agrees with the trainer's relative model."""
import math

import numpy as np
import pytest
from acas_dqn_ros.core.actions import ACTION_NAMES, COC
from acas_dqn_ros.core.config import EncounterModelConfig
from acas_dqn_ros.core.model import EncounterModel
from acas_dqn_ros.core.scenario import AircraftSpec, Scenario, fly_scenario, load_scenario, scenario_names
from acas_dqn_ros.core.world import (
    Kinematics,
    OwnshipPilot,
    StraightFlyer,
    noise_stream,
    period_min_separation,
    relative_states_at,
    relative_to,
    vertical_at,
)


class FixedNoise:
    def __init__(self, values):
        self.values = list(values)

    def standard_normal(self, n=None):
        if n is None:
            return self.values.pop(0)
        return np.array([self.values.pop(0) for _ in range(n)])


@pytest.mark.parametrize("code", range(6))
def test_world_period_equals_relative_transition(code):
    model = EncounterModel()
    rng = np.random.default_rng(code)
    for _ in range(20):
        own0 = Kinematics(0.0, *rng.uniform(-2000, 2000, 2), rng.uniform(-math.pi, math.pi), rng.uniform(10, 20))
        intr0 = Kinematics(0.0, *rng.uniform(-2000, 2000, 2), rng.uniform(-math.pi, math.pi), rng.uniform(10, 20))
        z_bank, z_own, z_int = rng.standard_normal(3)
        pilot = OwnshipPilot(model, own0, FixedNoise([z_bank, z_own]))
        pilot.begin_period(code)
        flyer = StraightFlyer(model, intr0, FixedNoise([z_int]))
        r_sep_world = period_min_separation(own0, intr0, model.config.dt_s)
        own1, intr1 = pilot.end_period(), flyer.end_period()
        s0 = relative_to(own0, intr0)
        s1, reward, r_sep, _ = model.transition(s0, code, z_bank, z_own, z_int)
        np.testing.assert_allclose(relative_to(own1, intr1), s1, rtol=1e-9, atol=1e-8)
        assert r_sep_world == pytest.approx(float(r_sep), abs=1e-8)


def test_late_advisory_in_a_period_moves_the_aircraft_the_same():
    model = EncounterModel()
    start = Kinematics(0.0, 0.0, 0.0, 0.3, 15.0)
    on_time = OwnshipPilot(model, start, noise_stream(9, 0))
    on_time.begin_period(ACTION_NAMES.index("LEFT_20"))
    late = OwnshipPilot(model, start, noise_stream(9, 0))
    late.begin_period(COC)
    late.set_advisory(ACTION_NAMES.index("LEFT_20"))
    assert on_time.end_period() == late.end_period()


def test_every_shipped_scenario_loads():
    names = scenario_names()
    for needed in ("head_on", "crossing", "overtaking", "random_conflict", "two_intruders"):
        assert needed in names
    model = EncounterModel()
    for name in names:
        s = load_scenario(name, model)
        assert s.intruders and s.duration_s > 0
    assert len(load_scenario("two_intruders").intruders) == 2



def test_the_random_conflict_is_the_same_whatever_the_policys_envelope():
    """Every process of a graph loads the scenario, some with the policy's model and some
    without: its conflict is drawn from the evaluator's default traffic (both aircraft at 10-20
    m/s), not from a policy's ownship envelope (8-30 m/s for the default)."""
    plain = load_scenario("random_conflict")
    wide = load_scenario("random_conflict", EncounterModel(EncounterModelConfig(own_speed_min_mps=8.0,
                                                                                own_speed_max_mps=30.0)))
    assert plain.ownship == wide.ownship and plain.intruders == wide.intruders
    assert 10.0 <= plain.ownship.speed_mps <= 20.0

def test_bad_scenario_is_a_clear_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="known: "):
        load_scenario("no_such_scenario")
    bad = tmp_path / "bad.yaml"
    bad.write_text("ownship: {id: o, x_m: 0}\nintruders: [{id: i, x_m: 1, y_m: 2, heading_deg: 0, speed_mps: 10}]\n")
    with pytest.raises(ValueError, match="ownship"):
        load_scenario(str(bad))


def test_noise_free_head_on_reference_matches_straight_line_geometry():
    model = EncounterModel(EncounterModelConfig(bank_noise_deg=0, coc_bank_noise_deg=0, speed_noise_mps=0))
    s = Scenario("t", AircraftSpec("own", 0, 0, 0, 15), (AircraftSpec("i", 1800, 40, 180, 15),), 100.0, 0)
    result = fly_scenario(s, model, advisor=None)
    assert result.min_separation_m["i"] == pytest.approx(40.0, abs=1e-6)
    assert result.advisories == [COC] * 20


@pytest.mark.parametrize("seed", range(4))
def test_the_cycles_relative_states_are_the_single_ones_bit_for_bit(seed):
    # decision_inputs_at computes in scalar Python what model.relative_state computes in numpy:
    # the node and the scenario runner must see the very same states
    rng = np.random.default_rng(seed)
    own = Kinematics(10.0, *rng.uniform(-5000, 5000, 2), rng.uniform(-10, 10), rng.uniform(0, 90))
    intruders = [Kinematics(10.0 - rng.uniform(0, 2), *rng.uniform(-1e5, 1e5, 2), rng.uniform(-10, 10),
                            rng.uniform(0, 90)) for _ in range(300)]
    intruders += [Kinematics(10.4, own.x_m, own.y_m, own.heading_rad + 2 * math.pi, 15.0),  # on top, same heading
                  Kinematics(10.4, own.x_m + 1.0, own.y_m, math.pi, 15.0), Kinematics(10.4, own.x_m, own.y_m - 1.0, -math.pi, 0.0),
                  Kinematics(10.0, 0.0, 0.0, math.nan, 15.0), Kinematics(10.0, 0.0, 0.0, math.inf, 15.0)]
    got = relative_states_at(own, intruders, 10.4)
    with np.errstate(invalid="ignore"):  # the inf heading
        want = np.stack([relative_to(own.at(10.4), intruder.at(10.4)) for intruder in intruders])
    np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize("own_known", [True, False])
def test_vectorized_vertical_inputs_match_the_single_ones(own_known):
    rng = np.random.default_rng(6)
    own = Kinematics(10.0, 0.0, 0.0, 0.0, 14.0, 95.0, -1.5, own_known)
    intruders = [Kinematics(10.0 - rng.uniform(0, 1), 500.0, 0.0, 0.0, 15.0, rng.uniform(0, 300),
                            rng.uniform(-4, 4), bool(i % 3)) for i in range(12)]
    h, vz_own, vz_int = vertical_at(own, intruders, 10.4)
    for k, intruder in enumerate(intruders):
        both = intruder.altitude_known and own_known
        want = intruder.at(10.4).z_m - own.at(10.4).z_m if both else np.nan
        np.testing.assert_array_equal(h[k], want)
        assert vz_int[k] == (intruder.vz_mps if intruder.altitude_known else 0.0)
        assert vz_own[k] == (-1.5 if own_known else 0.0)


@pytest.mark.parametrize("kind", ["random_turn", "manoeuvre"])
def test_a_turning_world_intruder_moves_as_the_relative_model_says(kind):
    """The world-frame intruder of a scenario (intruder_sim's) banks by the evaluator's rule
    and turns at the period's end: each period equals model.transition with its bank."""
    from acas_dqn_ros.core.intruders import IntruderModel
    model = EncounterModel()
    turns = IntruderModel.of(kind, kind, bank_noise_deg=6.0, turn_bank_deg=15.0,
                             **({"turn_start_prob": 0.4} if kind == "manoeuvre" else {}))
    rng = np.random.default_rng(4)
    own = Kinematics(0.0, 0.0, 0.0, 0.0, 15.0)
    flyer = StraightFlyer(model, Kinematics(0.0, 1500.0, 300.0, 2.5, 14.0), noise_stream(3, 1), turns)
    banks = []
    for _ in range(12):
        z_bank, z_own = rng.standard_normal(2)
        pilot = OwnshipPilot(model, own, FixedNoise([z_bank, z_own]))
        pilot.begin_period(COC)
        s0 = relative_to(own, flyer.state)
        bank = flyer.true_bank_deg
        banks.append(bank)
        intr1 = flyer.end_period()
        own = pilot.end_period()
        s1 = relative_to(own, intr1)
        # speed aside (its own stream), the relative state is the model's with the intruder's bank
        want, _, _, _ = model.transition(s0, COC, z_bank, z_own, 0.0, bank)
        np.testing.assert_allclose(s1[[0, 1, 2, 3]], want[[0, 1, 2, 3]], rtol=1e-9, atol=1e-8)
    assert np.abs(banks).max() > 5.0
    if kind == "manoeuvre":
        assert np.sum(np.abs(banks) > 10.0) >= 2  # deliberate turns, not noise alone


def _flown_encounter(seed: int, n_periods: int = 12):
    """An ownship turning by a planned advisory each period against a climbing head-on intruder:
    (each aircraft's state at every period start, samples of each at 5 Hz)."""
    from acas_dqn_ros.core.world import VerticalPlan

    model = EncounterModel()
    dt = model.config.dt_s
    plan = ["COC", "COC", "LEFT_10", "RIGHT_10", "STRAIGHT", "RIGHT_20", "LEFT_20", "STRAIGHT"]
    own = OwnshipPilot(model, Kinematics(10.0, 0.0, 0.0, 0.0, 15.0, 100.0), noise_stream(seed, 0),
                       VerticalPlan(1.0))
    intr = StraightFlyer(model, Kinematics(10.0, 1500.0, 80.0, math.pi, 15.0, 40.0), noise_stream(seed, 1),
                         vertical=VerticalPlan(2.0))
    starts, samples = [], {"own": [], "intr": []}
    for k in range(n_periods):
        own.begin_period(ACTION_NAMES.index(plan[k % len(plan)]))
        starts.append((own.state, intr.state))
        for j in range(int(round(dt / 0.2))):
            t = own.state.t_s + 0.2 * j
            samples["own"].append(own.state.at(t))
            samples["intr"].append(intr.state.at(t))
        own.end_period()
        intr.end_period()
    return model, starts, samples


@pytest.mark.parametrize("order", ["interleaved", "intruder_late", "shuffled"])
def test_encounter_separation_is_exact_whatever_the_arrival_order(order):
    """The monitor's measure: any state of each aircraft in a period gives the period's whole
    path, so states arriving late, out of order or one stream far behind the other change
    nothing (a loaded machine once delayed a stream by a period and the monitor's minimum
    came out 37-78 m too large)."""
    from acas_dqn_ros.core.timing import PeriodClock
    from acas_dqn_ros.core.world import EncounterSeparation, SeparationLimits, period_cylinder_separation

    model, starts, samples = _flown_encounter(3)
    c = model.config
    limits = SeparationLimits(c.r_min_m, c.nmac_vertical_m, c.los_vertical_m)
    want_range = min(period_min_separation(o, i, c.dt_s) for o, i in starts)
    want_cyl = min(period_cylinder_separation(o, i, c.dt_s, c.nmac_vertical_m) for o, i in starts)
    events = [("own", k) for k in samples["own"]], [("intr", k) for k in samples["intr"]]
    if order == "interleaved":
        stream = [e for pair in zip(*events) for e in pair]
    elif order == "intruder_late":
        stream = events[0] + events[1]
    else:
        stream = [e for pair in zip(*events) for e in pair]
        np.random.default_rng(0).shuffle(stream)
    sep = EncounterSeparation(PeriodClock(c.dt_s), 10.0, 10.0 + len(starts) * c.dt_s, limits)
    for who, kin in stream:
        sep.offer_ownship(kin) if who == "own" else sep.offer_intruder("intruder", kin)
    fig = sep.figures("intruder")
    assert fig.range_m == pytest.approx(want_range, abs=1e-9)
    assert fig.nmac_range_m == pytest.approx(want_cyl, abs=1e-9) or (math.isinf(want_cyl) and math.isinf(fig.nmac_range_m))
    z = [(i.z_m - o.z_m, i.z_m - o.z_m + (i.vz_mps - o.vz_mps) * c.dt_s) for o, i in starts]
    assert fig.vertical_m == pytest.approx(min(0.0 if a * b <= 0 else min(abs(a), abs(b)) for a, b in z), abs=1e-9)
    assert fig.loss_of_separation == any(period_cylinder_separation(o, i, c.dt_s, c.los_vertical_m) < c.r_min_m
                                         for o, i in starts)
    assert fig.loss_of_separation  # this encounter does lose separation: the flag is tested both ways below


def test_encounter_separation_so_far_covers_only_the_time_flown():
    from acas_dqn_ros.core.model import segment_min_distance
    from acas_dqn_ros.core.timing import PeriodClock
    from acas_dqn_ros.core.world import EncounterSeparation, SeparationLimits, relative_motion

    model, starts, samples = _flown_encounter(4, n_periods=6)
    c = model.config
    sep = EncounterSeparation(PeriodClock(c.dt_s), 10.0, None,
                              SeparationLimits(c.r_min_m, c.nmac_vertical_m, c.los_vertical_m))
    for o, i in zip(samples["own"], samples["intr"]):
        sep.offer_ownship(o)
        sep.offer_intruder("intruder", i)
    t = 10.0 + 3 * c.dt_s + 1.7  # 1.7 s into the fourth period
    p, v = relative_motion(*starts[3])
    partial = float(segment_min_distance(p[0], p[1], v[0] * 1.7, v[1] * 1.7))
    want = min([period_min_separation(o, i, c.dt_s) for o, i in starts[:3]] + [partial])
    assert sep.figures("intruder", until_s=t).range_m == pytest.approx(want, abs=1e-9)
    assert sep.figures("intruder").range_m == pytest.approx(
        min(period_min_separation(o, i, c.dt_s) for o, i in starts), abs=1e-9)
    assert sep.intruder_at("intruder", t).x_m == pytest.approx(starts[3][1].at(t).x_m, abs=1e-9)
