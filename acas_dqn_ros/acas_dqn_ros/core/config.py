"""Encounter model configuration: every constant of the paper's MDP, in one place.

A trade study on the reward or the dynamics changes these fields (in YAML or on the
command line), never the code.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from .intruders import TurnModel


DEFAULT_SPEED_TOLERANCE_MPS = 2.0
"""Speeds this far outside a policy's envelope are clamped onto it, not refused (m/s)."""


@dataclass(frozen=True)
class EncounterModelConfig:
    """The MDP of section II: states, reward and stochastic dynamics."""

    dt_s: float = 5.0
    """Advisory period: each advisory and its sampled true bank are held this long (s)."""
    gravity_mps2: float = 9.81
    """Gravitational acceleration used by the coordinated-turn equation (5) (m/s^2)."""
    range_max_m: float = 3000.0
    """Largest range of the state space; an intruder past it ends the encounter (m)."""
    own_speed_min_mps: float = 10.0
    """Lowest ownship ground speed of the envelope; the ownship's speed random walk is clipped
    here, and the node refuses a slower ownship report (its advisory is invalid) (m/s)."""
    own_speed_max_mps: float = 20.0
    """Highest ownship ground speed of the envelope (m/s)."""
    intruder_speed_min_mps: float = 10.0
    """Lowest intruder ground speed of the envelope (0: hovering); the node lists a slower track
    as not used, outside the envelope (m/s)."""
    intruder_speed_max_mps: float = 20.0
    """Highest intruder ground speed of the envelope; a faster track is not used, outside the
    envelope (m/s)."""
    bank_noise_deg: float = 4.0
    """Standard deviation of the true bank around an advised bank (deg)."""
    coc_bank_noise_deg: float = 10.0
    """Standard deviation of the true bank around 0 under clear-of-conflict (deg)."""
    speed_noise_mps: float = 2.0
    """Standard deviation of each aircraft's speed change per advisory period (m/s)."""
    speed_noise_edge_sds: float = 0.0
    """How the speed walk meets the envelope's edges in the policy's model. 0: the step is
    clipped there, which pulls a speed at an edge inward on average (+0.58 m/s a period at the
    lower edge under the table's 3-point quadrature), so a 20 m/s intruder closing from behind
    on a 10 m/s ownship looks to the model like an overtake that fades. k > 0: the noise's sd
    tapers near an edge to min(speed_noise_mps, d / k), d the distance to the nearer edge, so a
    speed has no drift of its own (exactly, for the table's quadrature, at k = sqrt(3), its
    outer point; a sampled step past an edge is still clipped). The worlds the evaluator and
    the simulators fly clip, whatever a policy's model says."""
    r_min_m: float = 500.0
    """Minimum allowable separation: the centre of the sigmoid separation penalty R1 (m)."""
    smoothing_c_m: float = 100.0
    """Smoothing C of the sigmoid separation penalty R1 (m)."""
    separation_weight: float = 1.0
    """Scale of R1; the paper's penalty peaks at about -1."""
    nmac_penalty: float = 0.0
    """Scale of a second, pointed separation penalty centred on nmac_m (the paper's suggestion
    of a more pointed reward): -nmac_penalty / (1 + exp((r_sep - nmac_m) / nmac_smoothing_m)).
    0 is the paper's reward."""
    nmac_smoothing_m: float = 30.0
    """Smoothing of the NMAC penalty (m)."""
    bank_penalty_per_deg2: float = 0.0002
    """R2 = -bank_penalty_per_deg2 * phi^2, phi the advised bank in degrees."""
    alert_penalty: float = 0.03
    """R3: penalty for any advisory other than clear-of-conflict, per advisory period."""
    nmac_m: float = 152.4
    """Near mid-air collision threshold used by the evaluator and the monitor (500 ft, m)."""
    intruder_bank_noise_deg: float = 0.0
    """Random-turn intruder: standard deviation of the intruder's true bank, drawn afresh each
    period (deg). 0 with no manoeuvres is the paper's straight-flying intruder."""
    intruder_turn_start_prob: float = 0.0
    """Manoeuvring intruder: probability per period that an intruder flying straight starts a
    deliberate turn (either sense, equally likely)."""
    intruder_turn_bank_deg: float = 15.0
    """Bank of a deliberate intruder turn (deg)."""
    intruder_turn_periods: float = 3.0
    """Mean length of a deliberate intruder turn, in periods (geometric, at least one)."""
    vertical_threshold_m: float = 30.48
    """Vertical closeness under which the separation penalty applies (m): the advisories are
    horizontal and pay only for a conflict that is vertically close or will be. Default: the
    NMAC's vertical limit (100 ft, ACAS X and VerticalCAS), so traffic that stays 60 m or more
    above or below is never a threat, whatever its horizontal geometry."""
    tau_max_s: float = 0.0
    """Vertical horizon of the altitude-aware (3-D) policy: tau, the time until the vertical
    separation falls under vertical_threshold_m at the present vertical rates, is an input
    (ACAS Xu's horizontal logic), and an intruder whose tau exceeds this is no threat (s).
    0 is the paper's flat model: every intruder is co-altitude."""
    nmac_vertical_m: float = 30.48
    """Vertical limit of the NMAC cylinder: an NMAC is horizontal separation under nmac_m and
    vertical under this at the same time (100 ft, ACAS X / DO-385 and VerticalCAS) (m)."""
    los_vertical_m: float = 76.2
    """Vertical limit of a loss of separation (horizontal under r_min_m and vertical under this
    at the same time): 250 ft, the vertical size of the small-UAS well-clear volume of ASTM
    F3442/F3442M (its horizontal 2000 ft is close to r_min_m) (m)."""
    own_vertical_rate_max_mps: float = 5.0
    """Largest ownship vertical rate modelled: small multirotors and small fixed-wing UAS climb
    and descend a few m/s (m/s)."""
    intruder_vertical_rate_max_mps: float = 5.0
    """Largest intruder vertical rate modelled (m/s); manned light aircraft climb and descend
    at up to about 10 m/s."""

    def __post_init__(self) -> None:
        problems = []
        for name in ("dt_s", "gravity_mps2", "range_max_m", "own_speed_min_mps", "smoothing_c_m", "nmac_m",
                     "nmac_smoothing_m", "vertical_threshold_m", "nmac_vertical_m", "los_vertical_m",
                     "own_vertical_rate_max_mps", "intruder_vertical_rate_max_mps"):
            if not getattr(self, name) > 0:
                problems.append(f"{name} must be > 0 (got {getattr(self, name)})")
        if not self.intruder_speed_min_mps >= 0:
            problems.append(f"intruder_speed_min_mps must be >= 0 (got {self.intruder_speed_min_mps})")
        for who in ("own", "intruder"):
            if not getattr(self, f"{who}_speed_max_mps") > getattr(self, f"{who}_speed_min_mps"):
                problems.append(f"{who}_speed_max_mps must be greater than {who}_speed_min_mps")
        for name in ("bank_noise_deg", "coc_bank_noise_deg", "speed_noise_mps", "speed_noise_edge_sds", "r_min_m",
                     "bank_penalty_per_deg2", "alert_penalty", "separation_weight", "nmac_penalty",
                     "intruder_turn_bank_deg", "tau_max_s"):
            if getattr(self, name) < 0:
                problems.append(f"{name} must be >= 0 (got {getattr(self, name)})")
        problems += [f"intruder_{problem}" for problem in self.intruder_turn_model.problems()]
        if self.vertical and abs(self.tau_max_s / self.dt_s - round(self.tau_max_s / self.dt_s)) > 1e-9:
            problems.append(f"tau_max_s must be a whole number of periods dt_s (got {self.tau_max_s})")
        if problems:
            raise ValueError("invalid encounter model config: " + "; ".join(problems))

    @property
    def intruder_turn_model(self) -> TurnModel:
        """The intruder's banking the MDP believes in (its intruder_* fields), in the shape
        the evaluator, the scenarios and the ROS intruder simulator fly."""
        return TurnModel(self.intruder_bank_noise_deg, self.intruder_turn_start_prob, self.intruder_turn_bank_deg,
                         self.intruder_turn_periods)

    @property
    def vertical(self) -> bool:
        """The altitude-aware model: policies take tau as an input."""
        return self.tau_max_s > 0.0

    @property
    def tau_layers_s(self) -> "list[float]":
        """The tau values the table solves exactly: 0, dt, 2 dt, ... up to tau_max_s."""
        n = int(round(self.tau_max_s / self.dt_s))
        return [k * self.dt_s for k in range(n + 1)] if self.vertical else [0.0]

    @property
    def intruder_turns(self) -> bool:
        """The intruder is not the paper's straight flyer."""
        return self.intruder_turn_model.turns

    @property
    def own_speed_range_mps(self) -> tuple[float, float]:
        return self.own_speed_min_mps, self.own_speed_max_mps

    @property
    def intruder_speed_range_mps(self) -> tuple[float, float]:
        return self.intruder_speed_min_mps, self.intruder_speed_max_mps

    def speed_range_mps(self, who: str) -> tuple[float, float]:
        """The envelope's ground speeds of the ownship or of an intruder (who)."""
        if who not in ("ownship", "intruder"):
            raise ValueError(f"who must be ownship or intruder (got {who!r})")
        return self.own_speed_range_mps if who == "ownship" else self.intruder_speed_range_mps

    def accepted_speed_range(self, who: str, tolerance_mps: float = DEFAULT_SPEED_TOLERANCE_MPS) -> tuple[float, float]:
        """Ground speeds a policy answers (who: ownship or intruder): its envelope widened by
        tolerance_mps, the speeds in the widening clamped onto the envelope; beyond it the node
        lists the track as not used (an ownship: the advisory is invalid) and the evaluator
        gives the intruder COC."""
        lo, hi = self.speed_range_mps(who)
        return max(0.0, lo - tolerance_mps), hi + tolerance_mps

    @property
    def largest_closing_mps(self) -> float:
        """The fastest closure in the envelope: head-on at both top speeds."""
        return self.own_speed_max_mps + self.intruder_speed_max_mps

    @property
    def look_ahead_s(self) -> float:
        """Time from range_max_m to contact at the largest closing speed: the shortest warning
        the state space holds (s)."""
        return self.range_max_m / self.largest_closing_mps

    def envelope(self) -> dict:
        """The envelope in one record (docs, diagnostics, policy metadata readers)."""
        return {"own_speed_mps": list(self.own_speed_range_mps),
                "intruder_speed_mps": list(self.intruder_speed_range_mps),
                "own_vertical_rate_max_mps": self.own_vertical_rate_max_mps,
                "intruder_vertical_rate_max_mps": self.intruder_vertical_rate_max_mps,
                "range_max_m": self.range_max_m, "look_ahead_s": round(self.look_ahead_s, 3)}

    def as_world(self, **fields) -> "EncounterModelConfig":
        """The model a world flies, from a policy's (its dynamics, noise and NMAC definition),
        with these fields over it: a world's speed walk is always the clipped one
        (speed_noise_edge_sds 0), whatever the policy's model believes of it."""
        return dataclasses.replace(self, **{"speed_noise_edge_sds": 0.0, **fields})

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, values: dict) -> "EncounterModelConfig":
        values = upgrade_legacy_fields(values)
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ValueError(f"unknown encounter model field(s): {', '.join(unknown)}")
        return cls(**{k: float(v) for k, v in values.items()})


LEGACY_FIELDS: dict[str, tuple[str, ...]] = {
    "speed_min_mps": ("own_speed_min_mps", "intruder_speed_min_mps"),
    "speed_max_mps": ("own_speed_max_mps", "intruder_speed_max_mps"),
    "vertical_rate_max_mps": ("own_vertical_rate_max_mps", "intruder_vertical_rate_max_mps"),
}
"""Fields of policy files and configs made before the ownship and intruder limits were
separate (issue 26): each one set both."""


def upgrade_legacy_fields(values: dict) -> dict:
    """A config record with its legacy fields (LEGACY_FIELDS) replaced by the fields they set;
    a record that gives both a legacy field and one of its replacements is refused."""
    values = dict(values)
    for old, new in LEGACY_FIELDS.items():
        if old in values:
            clash = [name for name in new if name in values]
            if clash:
                raise ValueError(f"encounter model field {old} is the legacy name of {', '.join(new)}; "
                                 f"give one or the other, not both")
            value = values.pop(old)
            for name in new:
                values[name] = value
    return values
