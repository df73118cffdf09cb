"""The belief over an intruder's kind, updated online from its track (the QMDP's belief).

A QMDP table over the intruder's kind holds one set of values per kind: a straight flyer and
the model's randomly banking intruder. With a fixed share (the solve's straight_intruder_share)
every intruder is believed 30 % straight for the whole encounter, which is the trade of issue
26: a higher share keeps a slow threat from behind (the straight kind's values alert on it), a
lower one keeps turning traffic. A track tells which kind it is: a straight flyer's heading
hardly changes from one period to the next, the turning kind's by tens of degrees. This is the
belief a QMDP is defined with (Q(b, a) = sum_k b_k Q_k(s, a), b filtered from the
observations), per intruder track, on two kinds:

- the straight kind: its apparent bank (the bank that would turn it by the observed heading
  change in one period, the model's coordinated turn) is N(0, observed_bank_sd_deg): a
  straight flyer's small corrections and the track's heading error;
- the turning kind: the model's intruder bank (`EncounterModel.intruder_bank_components`, sd
  intruder_bank_noise_deg) with the same observation error on top.

Either kind may become the other in any period with switch_prob (a straight flyer starts to
turn, a turning one rolls out), which keeps the belief inside [switch_prob, 1 - switch_prob]
and lets it follow a manoeuvre within a period or two. In the bank domain both kinds' densities
share the Jacobian of the heading change, so the likelihood ratio needs only the apparent bank.
ROS-free; the evaluator flies it (rollouts.simulate) and the advisory cycle carries one per
track (core.cycle), from the heading changes of its reports.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .config import EncounterModelConfig
from .model import EncounterModel

MIN_BELIEF_SPEED_MPS = 3.0
"""Below this speed a track's heading says nothing about its kind (a hovering drone's heading
is its velocity noise's): the belief is not updated."""


@dataclass(frozen=True)
class KindBeliefConfig:
    prior_straight: float = 0.3
    """The belief that a newly seen intruder flies straight (the solve's straight_intruder_share)."""
    observed_bank_sd_deg: float = 3.0
    """The straight kind's apparent bank sd (deg): the corrections of a straight flyer and the
    heading error of its track, both as the bank that would turn it by as much in one period
    (3 deg: 10 deg of heading per 5 s at 15 m/s, 2.5 deg at 60 m/s)."""
    switch_prob: float = 0.05
    """Probability per period that the intruder's kind changes (either way)."""

    def problems(self) -> list[str]:
        out = []
        if not 0.0 < self.prior_straight < 1.0:
            out.append(f"prior_straight must be in (0, 1) (got {self.prior_straight})")
        if not self.observed_bank_sd_deg > 0.0:
            out.append(f"observed_bank_sd_deg must be > 0 (got {self.observed_bank_sd_deg})")
        if not 0.0 < self.switch_prob < 0.5:
            out.append(f"switch_prob must be in (0, 0.5) (got {self.switch_prob})")
        return out

    def __post_init__(self) -> None:
        problems = self.problems()
        if problems:
            raise ValueError("invalid kind belief: " + "; ".join(problems))


def mix_kinds(straight, turning, share):
    """The QMDP's values at a belief: share * straight + (1 - share) * turning (arrays of one
    shape; share a scalar or broadcastable, e.g. (N, 1) per row)."""
    return turning + share * (straight - turning)


class KindBelief:
    """The update of the straight kind's probability from observed heading changes (vectorized
    over tracks), for the turning kind of one encounter model."""

    def __init__(self, model_config: EncounterModelConfig, config: KindBeliefConfig | None = None):
        self.config = config or KindBeliefConfig()
        self.model_config = model_config
        means, weights = EncounterModel(model_config).intruder_bank_components()
        obs = self.config.observed_bank_sd_deg
        self._turning_means = means
        self._turning_weights = weights
        self._turning_sd = float(np.hypot(model_config.intruder_bank_noise_deg, obs))
        self._straight_sd = float(obs)

    def initial(self, n: int) -> np.ndarray:
        """The belief of n newly seen tracks."""
        return np.full(n, self.config.prior_straight)

    def apparent_bank_deg(self, heading_change_rad, speed_mps) -> np.ndarray:
        """The bank (deg) that turns an aircraft at speed_mps by heading_change_rad in one
        period (the model's coordinated turn, inverted)."""
        c = self.model_config
        return np.rad2deg(np.arctan(np.asarray(heading_change_rad) * np.asarray(speed_mps) / (c.gravity_mps2 * c.dt_s)))

    def likelihood_ratio(self, apparent_bank_deg) -> np.ndarray:
        """p(bank | straight) / p(bank | turning) (the Jacobian to the heading change is common)."""
        b = np.asarray(apparent_bank_deg, dtype=np.float64)
        straight = np.exp(-0.5 * (b / self._straight_sd) ** 2) / self._straight_sd
        z = (b[..., None] - self._turning_means) / self._turning_sd
        turning = (self._turning_weights * np.exp(-0.5 * z ** 2)).sum(axis=-1) / self._turning_sd
        return straight / np.maximum(turning, 1e-300)

    def update(self, belief, heading_change_rad, speed_mps) -> np.ndarray:
        """The belief after one period in which each track's heading changed by
        heading_change_rad (left positive) at speed_mps; a non-finite change or a track slower
        than MIN_BELIEF_SPEED_MPS only ages the belief toward the switch equilibrium."""
        h = self.config.switch_prob
        b = np.asarray(belief, dtype=np.float64)
        predicted = b * (1.0 - h) + (1.0 - b) * h
        speed = np.asarray(speed_mps, dtype=np.float64)
        change = np.asarray(heading_change_rad, dtype=np.float64)
        informative = np.isfinite(change) & np.isfinite(speed) & (speed >= MIN_BELIEF_SPEED_MPS)
        bank = self.apparent_bank_deg(np.where(informative, change, 0.0), np.where(informative, speed, 1.0))
        odds = predicted / (1.0 - predicted) * self.likelihood_ratio(bank)  # finite: the ratio is at most 1e300
        return np.where(informative, np.clip(odds / (1.0 + odds), h, 1.0 - h), predicted)

    def after_periods(self, heading_changes_rad, speed_mps) -> np.ndarray:
        """The belief of tracks first seen H periods ago whose heading changed by
        heading_changes_rad (N, H) in those periods, at speed_mps (N,) or a scalar."""
        changes = np.asarray(heading_changes_rad, dtype=np.float64)
        belief = self.initial(changes.shape[0])
        for change in changes.T:
            belief = self.update(belief, change, speed_mps)
        return belief
