"""Intruder models of the evaluator, the scenarios and the ROS graph's intruder simulator,
and the one owner of the manoeuvre model's parameters (TurnModel), which the encounter
model's belief (EncounterModelConfig.intruder_turn_model) uses too."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .vertical import VerticalManoeuvres


INTRUDER_KINDS = ("straight", "random_turn", "manoeuvre", "equipped")


@dataclass(frozen=True)
class TurnModel:
    """How an intruder banks on its own, period by period: a true bank drawn afresh each
    period (sd bank_noise_deg) and, with turn_start_prob > 0, deliberate turns (start with
    that probability in a period with none under way, either sense equally likely, a bank of
    turn_bank_deg held for a geometric number of periods of mean turn_periods) with the
    random bank on top. All zeros: the paper's straight flyer. The one shape of these
    parameters: the evaluator's intruders (IntruderModel.turns), the scenarios and the ROS
    intruder simulator fly it, and the encounter model believes one
    (EncounterModelConfig.intruder_turn_model)."""

    bank_noise_deg: float = 0.0
    """sd of the intruder's true bank each period (deg; around its turn when manoeuvring)."""
    turn_start_prob: float = 0.0
    """Probability per straight period that a deliberate turn starts."""
    turn_bank_deg: float = 15.0
    """Bank of a deliberate turn (deg)."""
    turn_periods: float = 3.0
    """Mean length of a deliberate turn (periods, geometric, at least 1)."""

    FIELDS = ("bank_noise_deg", "turn_start_prob", "turn_bank_deg", "turn_periods")

    def problems(self) -> list[str]:
        out = []
        if not 0.0 <= self.bank_noise_deg < 80.0:
            out.append(f"bank_noise_deg must be in [0, 80) (got {self.bank_noise_deg})")
        if not 0.0 <= self.turn_start_prob <= 1.0:
            out.append(f"turn_start_prob must be in [0, 1] (got {self.turn_start_prob})")
        if not abs(self.turn_bank_deg) < 80.0:
            out.append(f"turn_bank_deg must stay under 80 deg (got {self.turn_bank_deg})")
        if not self.turn_periods >= 1.0:
            out.append(f"turn_periods must be >= 1 (got {self.turn_periods})")
        return out

    @property
    def turns(self) -> bool:
        """The intruder banks at all (not the paper's straight flyer)."""
        return self.bank_noise_deg > 0.0 or self.turn_start_prob > 0.0

    @property
    def turn_share(self) -> float:
        """Long-run share of periods spent in a deliberate turn: a turn starts in a period
        with probability p when none is under way and lasts D periods on average, so
        (1 - p) / p straight periods separate turns and the share is p D / (p D + 1 - p)."""
        p, d = self.turn_start_prob, self.turn_periods
        return p * d / (p * d + 1.0 - p) if p > 0.0 else 0.0

    def step_bank(self, remaining: np.ndarray, sense: np.ndarray, uniforms: np.ndarray, normals: np.ndarray):
        """One period of the intruder's own banking, vectorized over aircraft: its noise
        (uniforms (3, N): turn start, sense, length; normals (N,)) and its turn in progress
        (periods remaining, sense) -> (bank deg, remaining, sense) for this period. The one
        rule the evaluator's schedules and the world-frame intruders (scenarios, the ROS
        graph) follow."""
        bank = self.bank_noise_deg * np.asarray(normals, dtype=np.float64)
        if self.turn_start_prob <= 0.0:
            return bank, remaining, sense
        start = (remaining == 0) & (uniforms[0] < self.turn_start_prob)
        sense = np.where(start, np.where(uniforms[1] < 0.5, -1.0, 1.0), sense)
        p_continue = 1.0 - 1.0 / self.turn_periods
        if p_continue > 0:
            length = 1 + np.floor(np.log(np.maximum(uniforms[2], 1e-300)) / np.log(p_continue))
        else:
            length = np.ones(np.shape(remaining))
        remaining = np.where(start, np.minimum(length, 10_000).astype(np.int64), remaining)
        bank = bank + np.where(remaining > 0, sense * self.turn_bank_deg, 0.0)
        return bank, np.maximum(remaining - 1, 0), sense

    def bank_schedule(self, uniforms: np.ndarray, normals: np.ndarray) -> np.ndarray:
        """The true bank (deg) in every period, (N, T), from the noise: uniforms (3, N, T)
        for turn start, sense and length, normals (N, T)."""
        n, n_steps = normals.shape
        if not self.turns:
            return np.zeros((n, n_steps))
        bank = np.empty((n, n_steps))
        remaining = np.zeros(n, dtype=np.int64)
        sense = np.zeros(n)
        for t in range(n_steps):
            bank[:, t], remaining, sense = self.step_bank(remaining, sense, uniforms[:, :, t], normals[:, t])
        return bank


@dataclass(frozen=True)
class IntruderModel:
    """How the intruder flies in an evaluation: the paper's straight flyer, random turns (a
    true bank drawn each period), deliberate turns (manoeuvre: TurnModel's turns, random-turn
    noise on top), or equipped (a policy of its own, deciding from its own relative state
    and mode, flown with the pilot model; a world-frame simulation)."""

    name: str = "straight"
    kind: str = "straight"
    turns: TurnModel = TurnModel()
    """Its own banking (random_turn: bank_noise_deg only; manoeuvre: deliberate turns too)."""
    policy: str = "same"
    """equipped: `same` (each aircraft runs the policy evaluated) or a policy file."""
    vertical_change_prob: float = 0.0
    """Vertical manoeuvres: probability per period that a level intruder starts a climb or
    descent, or a climbing or descending one levels off (core.vertical.VerticalManoeuvres)."""
    vertical_rate_mps: float = 2.0
    """Rate of a started climb or descent (m/s)."""
    vertical_periods: float = 3.0
    """Mean length of a started climb or descent (periods)."""

    FLAT_FIELDS = TurnModel.FIELDS + ("vertical_change_prob", "vertical_rate_mps", "vertical_periods")
    """The fields a scenario file's intruder_model (and to_dict) names, flat."""

    @classmethod
    def of(cls, name: str, kind: str, policy: str = "same", **fields: float) -> "IntruderModel":
        """From flat fields: the TurnModel's and the vertical manoeuvres' (FLAT_FIELDS)."""
        unknown = sorted(set(fields) - set(cls.FLAT_FIELDS))
        if unknown:
            raise ValueError(f"unknown intruder model field(s) {', '.join(unknown)} (fields: {', '.join(cls.FLAT_FIELDS)})")
        turns = TurnModel(**{k: float(v) for k, v in fields.items() if k in TurnModel.FIELDS})
        vertical = {k: float(v) for k, v in fields.items() if k not in TurnModel.FIELDS}
        return cls(name, kind, turns, policy, **vertical)

    def to_dict(self) -> dict:
        """Flat: name, kind, policy and FLAT_FIELDS (what reports record)."""
        out = {"name": self.name, "kind": self.kind, "policy": self.policy}
        out.update({k: getattr(self.turns, k) for k in TurnModel.FIELDS})
        out.update({k: getattr(self, k) for k in self.FLAT_FIELDS if k not in TurnModel.FIELDS})
        return out

    def vertical_manoeuvres(self, rate_noise_mps: float) -> VerticalManoeuvres:
        return VerticalManoeuvres(rate_noise_mps, self.vertical_change_prob, self.vertical_rate_mps,
                                  self.vertical_periods)

    def __post_init__(self) -> None:
        if self.kind not in INTRUDER_KINDS:
            raise ValueError(f"intruder model kind must be one of {INTRUDER_KINDS} (got {self.kind!r})")
        problems = self.turns.problems()
        if self.kind != "manoeuvre" and self.turns.turn_start_prob > 0.0:
            problems.append(f"turn_start_prob is for kind manoeuvre (kind {self.kind!r})")
        if not self.banks and self.turns.bank_noise_deg > 0.0:
            problems.append(f"kind {self.kind!r} banks on no noise of its own (bank_noise_deg: random_turn, manoeuvre)")
        if problems:
            raise ValueError(f"invalid intruder model {self.name!r}: " + "; ".join(problems))

    @property
    def banks(self) -> bool:
        """The intruder banks on its own (random turns or manoeuvres)."""
        return self.kind in ("random_turn", "manoeuvre")

    def bank_schedule(self, uniforms: np.ndarray, normals: np.ndarray) -> np.ndarray:
        """The intruder's true bank (deg) in every period, (N, T); zeros when straight or
        equipped (an equipped intruder's bank comes from its advisories)."""
        if not self.banks:
            return np.zeros(normals.shape)
        return self.turns.bank_schedule(uniforms, normals)


def default_intruder_models() -> list[IntruderModel]:
    """The evaluator's intruder models: straight (the paper), random turns at sd 5 and 10 deg,
    deliberate 15-deg turns (one start in 10 periods on average, 3 periods long) with vertical
    manoeuvres (one change in 10 periods: climbs and descents at 2 m/s, level-offs), and both
    aircraft equipped with the same policy."""
    return [
        IntruderModel("straight"),
        IntruderModel.of("random_turn_5deg", "random_turn", bank_noise_deg=5.0),
        IntruderModel.of("random_turn_10deg", "random_turn", bank_noise_deg=10.0),
        IntruderModel.of("manoeuvre", "manoeuvre", bank_noise_deg=2.0, turn_start_prob=0.1, turn_bank_deg=15.0,
                         turn_periods=3.0, vertical_change_prob=0.1, vertical_rate_mps=2.0, vertical_periods=3.0),
        IntruderModel("equipped", "equipped"),
    ]


