"""The belief over the intruder's kind, updated from its track (core.kind_belief, ROS-free)."""
from __future__ import annotations

import numpy as np
import pytest
from acas_dqn_ros.core.config import EncounterModelConfig
from acas_dqn_ros.core.kind_belief import MIN_BELIEF_SPEED_MPS, KindBelief, KindBeliefConfig
from acas_dqn_ros.core.model import EncounterModel

TURNING = EncounterModelConfig(intruder_bank_noise_deg=10.0)


def test_a_straight_track_is_believed_straight_and_a_turning_one_turning():
    belief = KindBelief(TURNING)
    h = belief.config.switch_prob
    straight = belief.initial(1)
    turning = belief.initial(1)
    model = EncounterModel(TURNING)
    for _ in range(6):
        straight = belief.update(straight, np.zeros(1), np.full(1, 15.0))
        turning = belief.update(turning, model.intruder_turn_rad(np.full(1, 12.0), 15.0), np.full(1, 15.0))
    assert straight[0] > 0.9 and straight[0] <= 1 - h
    assert turning[0] == pytest.approx(h)
    # one period of a 15-deg turn after flying straight: no longer believed straight
    after = belief.update(straight, model.intruder_turn_rad(np.full(1, 15.0), 15.0), np.full(1, 15.0))
    assert after[0] < 0.2


def test_the_likelihood_ratio_at_no_turn_is_the_ratio_of_the_two_spreads():
    belief = KindBelief(TURNING, KindBeliefConfig(observed_bank_sd_deg=3.0))
    assert belief.likelihood_ratio(0.0) == pytest.approx(np.hypot(10.0, 3.0) / 3.0)
    # the apparent bank inverts the model's coordinated turn
    model = EncounterModel(TURNING)
    for bank, speed in ((7.0, 12.0), (-20.0, 30.0)):
        assert belief.apparent_bank_deg(model.intruder_turn_rad(bank, speed), speed) == pytest.approx(bank)


def test_a_hovering_or_unobserved_track_only_ages_its_belief():
    belief = KindBelief(TURNING)
    h = belief.config.switch_prob
    b = np.array([0.9, 0.9, 0.9])
    out = belief.update(b, np.array([0.5, np.nan, 0.0]), np.array([MIN_BELIEF_SPEED_MPS / 2, 15.0, np.nan]))
    np.testing.assert_allclose(out, 0.9 * (1 - h) + 0.1 * h)


def test_a_straight_model_has_no_turning_kind_to_tell_apart():
    # the likelihoods of both kinds at the model's own straight intruder are equal in spread
    # only when the turning kind has no noise: then any heading change is the observation's
    belief = KindBelief(EncounterModelConfig())
    assert belief.likelihood_ratio(5.0) == pytest.approx(1.0)


@pytest.mark.parametrize("bad", [dict(prior_straight=0.0), dict(prior_straight=1.0), dict(observed_bank_sd_deg=0.0),
                                 dict(switch_prob=0.0), dict(switch_prob=0.5)])
def test_an_invalid_belief_config_says_what_is_wrong(bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        KindBeliefConfig(**bad)
