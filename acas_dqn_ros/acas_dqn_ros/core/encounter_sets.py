"""Encounter sets of the evaluator: drawn from a seed, straight-line geometry with a chosen
time and distance of closest approach, a vertical profile, and the standard-normal noise of
every step. Each policy compared flies the very same encounters with the very same noise.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .model import EncounterModel, segment_min_distance
from .vertical import VerticalManoeuvres

if TYPE_CHECKING:
    from .intruders import IntruderModel


DEFAULT_MIN_CLOSING_MPS = 1.0
"""The evaluator's closing-speed floor: slow overtakes and slow same-direction encounters are
in the sets (the floor was 5 m/s before issue 26, hiding most of the overtaking hole)."""
DEFAULT_POST_CPA_S = 160.0
"""Time flown past the latest closest approach (40 s before issue 26): chosen where the
default's NMAC count stops growing with it (docs/results.md, "The evaluator's defaults")."""

@dataclass(frozen=True)
class IntruderClass:
    """The traffic of one evaluation: the intruder's and the ownship's ground speeds, the
    intruder's largest vertical rate, and the range the encounters start within."""

    intruder_speed_mps: tuple[float, float]
    own_speed_mps: tuple[float, float] = (10.0, 20.0)
    intruder_vertical_rate_max_mps: float = 5.0
    start_range_m: float = 3000.0
    """Conflicts start within this range (the closest approach 40-80 s ahead at the fastest
    closure needs 80 s x the largest closing speed)."""
    description: str = ""

    def world(self, config):
        """The encounter model the aircraft fly in (speed random walks clipped to this class),
        from the policy's config (EncounterModelConfig.as_world)."""
        return config.as_world(
            own_speed_min_mps=self.own_speed_mps[0], own_speed_max_mps=self.own_speed_mps[1],
            intruder_speed_min_mps=self.intruder_speed_mps[0], intruder_speed_max_mps=self.intruder_speed_mps[1],
            intruder_vertical_rate_max_mps=self.intruder_vertical_rate_max_mps, range_max_m=self.start_range_m)


INTRUDER_CLASSES: dict[str, IntruderClass] = {
    "slow": IntruderClass((0.0, 10.0), description="hovering and slow multirotors, paragliders, paramotors"),
    "drone": IntruderClass((10.0, 20.0), description="small UAS at cruise (the paper's traffic, and the sets before "
                                                      "issue 26)"),
    "manned": IntruderClass((30.0, 80.0), intruder_vertical_rate_max_mps=10.0, start_range_m=8800.0,
                            description="light aircraft and helicopters"),
}
"""The evaluator's traffic classes (issue 26); ownship 10-20 m/s in each, so a class changes
the intruder only. drone is the evaluator's traffic before the classes."""
DEFAULT_INTRUDER_CLASS = "drone"

SET_ROLES = ("conflict", "nuisance")
SET_VERTICAL_KINDS = ("co_altitude", "converging", "separated")
NUISANCE_SET_NAMES = ("benign", "vertically_separated")


TRACK_HISTORY_STREAM = 7_191
"""The second seed word of the intruders' track histories (EncounterSet.history_banks)."""


@dataclass(frozen=True)
class EncounterSetConfig:
    """A seeded set of encounters, straight-line closest approach as given."""

    name: str = "conflict"
    n_encounters: int = 100_000
    seed: int = 12345
    t_cpa_min_s: float = 40.0
    """Earliest straight-line closest approach after the start (s)."""
    t_cpa_max_s: float = 80.0
    """Latest straight-line closest approach after the start (s)."""
    miss_min_m: float = 0.0
    """Smallest straight-line miss distance (m)."""
    miss_max_m: float = 150.0
    """Largest straight-line miss distance (m)."""
    post_cpa_s: float = DEFAULT_POST_CPA_S
    """Time flown past the latest closest approach (s): long enough that slow overtakes and
    any re-encounter after an alert are flown to their end (DEFAULT_POST_CPA_S)."""
    start_inside_range: bool = True
    """Keep only encounters whose initial range is within the model's range_max_m."""
    min_closing_mps: float = DEFAULT_MIN_CLOSING_MPS
    """Smallest relative speed; slower pairs are redrawn (1 m/s: slow overtakes are in)."""
    role: str = ""
    """conflict (NMAC and LoS risk ratios against COC) or nuisance (any alert is a false alert);
    empty: nuisance for the sets named benign or vertically_separated, conflict otherwise."""
    vertical: str = "co_altitude"
    """co_altitude (both level at one altitude: the paper's flat encounter), converging (the
    intruder climbs or descends so that it is within h_cpa_max_m vertically at the straight-line
    horizontal closest approach) or separated (60-300 m apart vertically throughout)."""
    vertical_rate_noise_mps: float = 0.25
    """sd of each aircraft's vertical rate around its planned rate, each period (m/s)."""
    h_cpa_max_m: float = 30.0
    """converging: largest vertical separation at the horizontal closest approach (m)."""
    vz_min_mps: float = 1.0
    """converging: smallest vertical closing rate (m/s)."""
    vz_max_mps: float = 4.0
    """converging: largest vertical closing rate (m/s)."""
    h_min_m: float = 60.0
    """separated: smallest vertical separation (m)."""
    h_max_m: float = 300.0
    """separated: largest vertical separation (m)."""
    intruder_class: str = DEFAULT_INTRUDER_CLASS
    """The traffic (INTRUDER_CLASSES): speeds drawn and flown, and the start range."""
    own_speed_mps: tuple[float, float] | None = None
    """The ownship's ground speeds drawn and flown (m/s); None: the class's (10-20 m/s)."""
    track_history_periods: int = 0
    """Periods the intruder's track was seen before the encounter starts, the intruder flying as
    its model says (drawn from a stream of their own, so the encounters and their noise do not
    change): what a policy with a belief over the intruder's kind has read when the encounter
    starts. 0: nothing, the belief starts at its prior."""

    @property
    def traffic(self) -> IntruderClass:
        traffic = INTRUDER_CLASSES[self.intruder_class]
        if self.own_speed_mps is None:
            return traffic
        return dataclasses.replace(traffic, own_speed_mps=tuple(float(v) for v in self.own_speed_mps))

    def __post_init__(self) -> None:
        if self.intruder_class not in INTRUDER_CLASSES:
            raise ValueError(f"encounter set {self.name}: intruder_class must be one of {sorted(INTRUDER_CLASSES)} "
                             f"(got {self.intruder_class!r})")
        if self.own_speed_mps is not None:
            lo, hi = self.own_speed_mps
            if not 0.0 < lo <= hi:
                raise ValueError(f"encounter set {self.name}: own_speed_mps must be 0 < min <= max (got {lo}, {hi})")
        if not (isinstance(self.track_history_periods, int) and self.track_history_periods >= 0):
            raise ValueError(f"encounter set {self.name}: track_history_periods must be a whole number >= 0 "
                             f"(got {self.track_history_periods!r})")
        if not self.role:
            object.__setattr__(self, "role", "nuisance" if self.name in NUISANCE_SET_NAMES else "conflict")
        if self.role not in SET_ROLES or self.vertical not in SET_VERTICAL_KINDS:
            raise ValueError(f"encounter set {self.name}: role must be one of {SET_ROLES} and vertical one of "
                             f"{SET_VERTICAL_KINDS} (got {self.role!r}, {self.vertical!r})")


def default_sets(n_encounters: int = 100_000, seed: int = 12345, t_cpa_s: tuple[float, float] = (40.0, 80.0),
                 conflict_miss_m: tuple[float, float] = (0.0, 150.0), benign_miss_m: tuple[float, float] = (1500.0, 3000.0),
                 flat: bool = False, min_closing_mps: float = DEFAULT_MIN_CLOSING_MPS,
                 post_cpa_s: float = DEFAULT_POST_CPA_S,
                 intruder_class: str = DEFAULT_INTRUDER_CLASS,
                 own_speed_mps: tuple[float, float] | None = None,
                 track_history_periods: int = 0) -> list[EncounterSetConfig]:
    """The evaluator's default sets: co-altitude conflicts (miss under 150 m, closest approach
    40-80 s ahead), vertically converging conflicts (the same horizontal draw, the intruder
    climbing or descending through the ownship's altitude at closest approach), vertically
    separated traffic (the same horizontal conflicts 60-300 m above or below: any alert is a
    false alert) and benign encounters (miss 1500-3000 m, co-altitude); flat: the two
    co-altitude sets only; intruder_class: the traffic (INTRUDER_CLASSES); own_speed_mps: the
    ownship's speeds in place of the class's; track_history_periods: the intruder's track seen
    before each encounter starts (EncounterSetConfig). acas-eval's flags set the arguments."""
    common = {"n_encounters": n_encounters, "t_cpa_min_s": t_cpa_s[0], "t_cpa_max_s": t_cpa_s[1],
              "min_closing_mps": min_closing_mps, "post_cpa_s": post_cpa_s, "intruder_class": intruder_class,
              "own_speed_mps": own_speed_mps, "track_history_periods": track_history_periods}
    conflict_miss = {"miss_min_m": conflict_miss_m[0], "miss_max_m": conflict_miss_m[1]}
    sets = [EncounterSetConfig("conflict", seed=seed, **common, **conflict_miss)]
    if not flat:
        sets += [EncounterSetConfig("vertical_conflict", seed=seed + 2, vertical="converging", **common, **conflict_miss),
                 EncounterSetConfig("vertically_separated", seed=seed + 3, role="nuisance", vertical="separated",
                                    **common, **conflict_miss)]
    sets.append(EncounterSetConfig("benign", seed=seed + 1, miss_min_m=benign_miss_m[0], miss_max_m=benign_miss_m[1],
                                   start_inside_range=False, role="nuisance", **common))
    return sets


@dataclass
class EncounterSet:
    config: EncounterSetConfig
    initial_states: np.ndarray  # (N, 5)
    noise: np.ndarray  # (3, N, T): bank, ownship speed, intruder speed
    t_cpa_s: np.ndarray
    miss_m: np.ndarray
    intruder_normals: np.ndarray | None = None  # (N, T): the intruder's bank noise or pilot noise
    intruder_uniforms: np.ndarray | None = None  # (3, N, T): manoeuvre start, sense, length
    h0_m: np.ndarray | None = None  # (N,) intruder minus ownship altitude at the start
    vz_plan_mps: np.ndarray | None = None  # (2, N) planned vertical rates: ownship, intruder
    vertical_normals: np.ndarray | None = None  # (2, N, T) vertical-rate noise: ownship, intruder
    vertical_uniforms: np.ndarray | None = None  # (3, N, T) the intruder's vertical manoeuvres
    excluded_nmac_at_start: int = 0
    """Drawn encounters redrawn because they were within the NMAC radius in the first period,
    before any advisory can act (both aircraft fly straight through a period)."""

    @property
    def n_steps(self) -> int:
        return self.noise.shape[2]

    def vertical_profile(self, intruder: "IntruderModel", model: EncounterModel):
        """(h (N, T + 1), vz_own (N, T), vz_int (N, T)): the relative altitude at every period
        boundary and each aircraft's vertical rate in every period, the intruder manoeuvring as
        its model says (not in a vertically separated set, which must stay separated). The
        advisories are horizontal, so the vertical motion does not depend on the policy."""
        noise = self.config.vertical_rate_noise_mps
        own_cap, int_cap = model.config.own_vertical_rate_max_mps, model.config.intruder_vertical_rate_max_mps
        own = VerticalManoeuvres(noise).rate_schedule(self.vz_plan_mps[0], self.vertical_uniforms, self.vertical_normals[0])
        manoeuvres = intruder.vertical_manoeuvres(noise) if self.config.vertical != "separated" else VerticalManoeuvres(noise)
        intr = manoeuvres.rate_schedule(self.vz_plan_mps[1], self.vertical_uniforms, self.vertical_normals[1])
        own, intr = np.clip(own, -own_cap, own_cap), np.clip(intr, -int_cap, int_cap)
        h = np.empty((len(self.h0_m), self.n_steps + 1))
        h[:, 0] = self.h0_m
        h[:, 1:] = self.h0_m[:, None] + np.cumsum((intr - own) * model.config.dt_s, axis=1)
        return h, own, intr

    def intruder_banks(self, intruder: "IntruderModel") -> np.ndarray:
        return intruder.bank_schedule(self.intruder_uniforms, self.intruder_normals)

    def history_banks(self, intruder: "IntruderModel") -> np.ndarray:
        """The intruder's true bank (deg) in each of the config's track_history_periods before
        the start, (N, H), flown by its model (zeros for a straight or equipped intruder, which
        flies COC's straight course far off), from a stream seeded apart from the set's own."""
        n, periods = len(self.initial_states), self.config.track_history_periods
        rng = np.random.default_rng([self.config.seed, TRACK_HISTORY_STREAM])
        normals = rng.standard_normal((n, periods))
        return intruder.bank_schedule(rng.random((3, n, periods)), normals)


def world_model(cfg: EncounterSetConfig, model: EncounterModel) -> EncounterModel:
    """The model a set's aircraft fly in: the policy's, with the set's traffic class."""
    return EncounterModel(cfg.traffic.world(model.config))


def make_encounter_set(cfg: EncounterSetConfig, model: EncounterModel) -> EncounterSet:
    """The set's encounters in model, which is the set's world (world_model)."""
    mc = model.config
    rng = np.random.default_rng(cfg.seed)
    n = cfg.n_encounters
    rows = []
    have = 0
    excluded = 0
    while have < n:
        m = max(2 * (n - have), 1024)
        v_own = rng.uniform(mc.own_speed_min_mps, mc.own_speed_max_mps, m)
        v_int = rng.uniform(mc.intruder_speed_min_mps, mc.intruder_speed_max_mps, m)
        psi = rng.uniform(-np.pi, np.pi, m)
        t_cpa = rng.uniform(cfg.t_cpa_min_s, cfg.t_cpa_max_s, m)
        miss = rng.uniform(cfg.miss_min_m, cfg.miss_max_m, m)
        side = rng.choice([-1.0, 1.0], m)
        vrel = np.stack([v_int * np.cos(psi) - v_own, v_int * np.sin(psi)], axis=1)
        speed = np.linalg.norm(vrel, axis=1)
        ok = speed >= cfg.min_closing_mps
        normal = np.stack([-vrel[:, 1], vrel[:, 0]], axis=1) / np.maximum(speed, 1e-9)[:, None]
        p0 = miss[:, None] * side[:, None] * normal - vrel * t_cpa[:, None]
        r0 = np.linalg.norm(p0, axis=1)
        if cfg.start_inside_range:
            ok &= r0 <= mc.range_max_m
        at_start = segment_min_distance(p0[:, 0], p0[:, 1], vrel[:, 0] * mc.dt_s, vrel[:, 1] * mc.dt_s) < mc.nmac_m
        # counted until the set is full (the rest of the last batch is never looked at)
        kept_so_far = np.cumsum(ok & ~at_start)
        excluded += int((ok & at_start & (kept_so_far < n - have)).sum())
        ok &= ~at_start
        states = np.stack([r0, np.arctan2(p0[:, 1], p0[:, 0]), psi, v_own, v_int], axis=1)
        rows.append((states[ok], t_cpa[ok], miss[ok]))
        have += int(ok.sum())
    states = np.concatenate([r[0] for r in rows])[:n]
    t_cpa = np.concatenate([r[1] for r in rows])[:n]
    miss = np.concatenate([r[2] for r in rows])[:n]
    n_steps = int(math.ceil((cfg.t_cpa_max_s + cfg.post_cpa_s) / mc.dt_s))
    noise = rng.standard_normal((3, n, n_steps))
    # drawn after the paper's noise, so a set's straight-intruder rollouts stay as they were
    intruder_normals = rng.standard_normal((n, n_steps))
    intruder_uniforms = rng.random((3, n, n_steps))
    h0, vz_plan = vertical_draw(cfg, mc, t_cpa, n_steps * mc.dt_s, np.random.default_rng([cfg.seed, 3]))
    vrng = np.random.default_rng([cfg.seed, 4])
    return EncounterSet(cfg, states, noise, t_cpa, miss, intruder_normals, intruder_uniforms, h0, vz_plan,
                        vrng.standard_normal((2, n, n_steps)), vrng.random((3, n, n_steps)), excluded)


def vertical_draw(cfg: EncounterSetConfig, mc, t_cpa_s: np.ndarray, duration_s: float, rng: np.random.Generator):
    """Initial relative altitude (N,) and planned vertical rates (2, N) of a set (its own
    generator, so the horizontal draws are those of the flat evaluator)."""
    n = len(t_cpa_s)
    h0, plan = np.zeros(n), np.zeros((2, n))
    if cfg.vertical == "converging":
        own = np.where(rng.random(n) < 0.5, 0.0, rng.uniform(-2.0, 2.0, n))
        rel = rng.choice([-1.0, 1.0], n) * rng.uniform(cfg.vz_min_mps, cfg.vz_max_mps, n)
        intr = np.clip(own + rel, -mc.intruder_vertical_rate_max_mps, mc.intruder_vertical_rate_max_mps)
        h_cpa = rng.uniform(-cfg.h_cpa_max_m, cfg.h_cpa_max_m, n)
        h0 = h_cpa - (intr - own) * t_cpa_s
        plan = np.stack([own, intr])
    elif cfg.vertical == "separated":
        side = rng.choice([-1.0, 1.0], n)
        away = np.where(rng.random(n) < 0.3, rng.uniform(0.5, 2.0, n), 0.0)  # 30 %: the intruder climbs or descends away
        # 3 sd of the altitude's random walk (both rates noisy) kept from both bounds
        margin = 3.0 * math.sqrt(2.0) * cfg.vertical_rate_noise_mps * mc.dt_s * math.sqrt(duration_s / mc.dt_s)
        bottom = cfg.h_min_m + margin
        away = np.minimum(away, max(cfg.h_max_m - margin - bottom - 1.0, 0.0) / duration_s)
        top = np.maximum(bottom + 1.0, cfg.h_max_m - margin - away * duration_s)
        h0 = side * rng.uniform(bottom, top)
        plan = np.stack([np.zeros(n), side * away])
    return h0, plan


