"""Closed-loop Monte Carlo evaluation in the core encounter model, vectorized.

Encounter sets are drawn from a seed: straight-line geometry with a chosen time and
distance of closest approach, and the standard-normal noise of every step. Each policy
compared flies the very same encounters with the very same noise.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from .actions import COC, IS_ALERT, NUM_ACTIONS, RANGE, STATE_DIM, TURN_SENSE
from .advisor import INITIAL_MODE, Advisor
from .model import EncounterModel, relative_state, segment_min_distance, wrap_angle
from .vertical import VerticalManoeuvres, window_min_distance


SET_ROLES = ("conflict", "nuisance")
SET_VERTICAL_KINDS = ("co_altitude", "converging", "separated")
NUISANCE_SET_NAMES = ("benign", "vertically_separated")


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
    post_cpa_s: float = 40.0
    """Time flown past the latest closest approach (s)."""
    start_inside_range: bool = True
    """Keep only encounters whose initial range is within the model's range_max_m."""
    min_closing_mps: float = 5.0
    """Smallest relative speed; slower pairs barely meet and are redrawn."""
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

    def __post_init__(self) -> None:
        if not self.role:
            object.__setattr__(self, "role", "nuisance" if self.name in NUISANCE_SET_NAMES else "conflict")
        if self.role not in SET_ROLES or self.vertical not in SET_VERTICAL_KINDS:
            raise ValueError(f"encounter set {self.name}: role must be one of {SET_ROLES} and vertical one of "
                             f"{SET_VERTICAL_KINDS} (got {self.role!r}, {self.vertical!r})")


def default_sets(n_encounters: int = 100_000, seed: int = 12345) -> list[EncounterSetConfig]:
    """The evaluator's default sets: co-altitude conflicts (miss under 150 m, closest approach
    40-80 s ahead), vertically converging conflicts (the same horizontal draw, the intruder
    climbing or descending through the ownship's altitude at closest approach), vertically
    separated traffic (the same horizontal conflicts 60-300 m above or below: any alert is a
    false alert) and benign encounters (miss 1500-3000 m, co-altitude)."""
    return [
        EncounterSetConfig("conflict", n_encounters, seed),
        EncounterSetConfig("vertical_conflict", n_encounters, seed + 2, vertical="converging"),
        EncounterSetConfig("vertically_separated", n_encounters, seed + 3, role="nuisance", vertical="separated"),
        EncounterSetConfig("benign", n_encounters, seed + 1, miss_min_m=1500.0, miss_max_m=3000.0,
                           start_inside_range=False, role="nuisance"),
    ]


INTRUDER_KINDS = ("straight", "random_turn", "manoeuvre", "equipped")


@dataclass(frozen=True)
class IntruderModel:
    """How the intruder flies in an evaluation: the paper's straight flyer, random turns (a
    true bank drawn each period), deliberate turns (start with a probability per period, a
    bank of either sense held for a geometric number of periods, random-turn noise on top),
    or equipped (a policy of its own, deciding from its own relative state and mode, flown
    with the pilot model; a world-frame simulation)."""

    name: str = "straight"
    kind: str = "straight"
    bank_noise_deg: float = 0.0
    """sd of the intruder's true bank each period (random_turn; manoeuvre: around its turn)."""
    turn_start_prob: float = 0.0
    """manoeuvre: probability per straight period that a turn starts."""
    turn_bank_deg: float = 15.0
    """manoeuvre: bank of a turn (deg)."""
    turn_periods: float = 3.0
    """manoeuvre: mean length of a turn (periods, geometric, at least 1)."""
    policy: str = "same"
    """equipped: `same` (each aircraft runs the policy evaluated) or a policy file."""
    vertical_change_prob: float = 0.0
    """Vertical manoeuvres: probability per period that a level intruder starts a climb or
    descent, or a climbing or descending one levels off (core.vertical.VerticalManoeuvres)."""
    vertical_rate_mps: float = 2.0
    """Rate of a started climb or descent (m/s)."""
    vertical_periods: float = 3.0
    """Mean length of a started climb or descent (periods)."""

    def vertical_manoeuvres(self, rate_noise_mps: float) -> VerticalManoeuvres:
        return VerticalManoeuvres(rate_noise_mps, self.vertical_change_prob, self.vertical_rate_mps,
                                  self.vertical_periods)

    def __post_init__(self) -> None:
        if self.kind not in INTRUDER_KINDS:
            raise ValueError(f"intruder model kind must be one of {INTRUDER_KINDS} (got {self.kind!r})")
        if self.bank_noise_deg < 0 or not 0 <= self.turn_start_prob <= 1 or self.turn_periods < 1:
            raise ValueError(f"invalid intruder model {self}")

    @property
    def turns(self) -> bool:
        """The intruder banks on its own (random turns or manoeuvres)."""
        return self.kind in ("random_turn", "manoeuvre")

    def step_bank(self, remaining: np.ndarray, sense: np.ndarray, uniforms: np.ndarray, normals: np.ndarray):
        """One period of the intruder's own banking, vectorized over aircraft: its noise
        (uniforms (3, N): turn start, sense, length; normals (N,)) and its turn in progress
        (periods remaining, sense) -> (bank deg, remaining, sense) for this period. The one
        rule the evaluator's schedules and the world-frame intruders (scenarios, the ROS
        graph) follow."""
        bank = self.bank_noise_deg * np.asarray(normals, dtype=np.float64)
        if self.kind != "manoeuvre":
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
        """The intruder's true bank (deg) in every period, (N, T), from its noise: uniforms
        (3, N, T) for turn start, sense and length, normals (N, T); zeros when straight or
        equipped (an equipped intruder's bank comes from its advisories)."""
        n, n_steps = normals.shape
        if not self.turns:
            return np.zeros((n, n_steps))
        bank = np.empty((n, n_steps))
        remaining = np.zeros(n, dtype=np.int64)
        sense = np.zeros(n)
        for t in range(n_steps):
            bank[:, t], remaining, sense = self.step_bank(remaining, sense, uniforms[:, :, t], normals[:, t])
        return bank


def default_intruder_models() -> list[IntruderModel]:
    """The evaluator's intruder models: straight (the paper), random turns at sd 5 and 10 deg,
    deliberate 15-deg turns (one start in 10 periods on average, 3 periods long) with vertical
    manoeuvres (one change in 10 periods: climbs and descents at 2 m/s, level-offs), and both
    aircraft equipped with the same policy."""
    return [
        IntruderModel("straight"),
        IntruderModel("random_turn_5deg", "random_turn", bank_noise_deg=5.0),
        IntruderModel("random_turn_10deg", "random_turn", bank_noise_deg=10.0),
        IntruderModel("manoeuvre", "manoeuvre", bank_noise_deg=2.0, turn_start_prob=0.1, turn_bank_deg=15.0,
                      turn_periods=3.0, vertical_change_prob=0.1, vertical_rate_mps=2.0, vertical_periods=3.0),
        IntruderModel("equipped", "equipped"),
    ]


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

    @property
    def n_steps(self) -> int:
        return self.noise.shape[2]

    def vertical_profile(self, intruder: "IntruderModel", model: EncounterModel):
        """(h (N, T + 1), vz_own (N, T), vz_int (N, T)): the relative altitude at every period
        boundary and each aircraft's vertical rate in every period, the intruder manoeuvring as
        its model says (not in a vertically separated set, which must stay separated). The
        advisories are horizontal, so the vertical motion does not depend on the policy."""
        noise = self.config.vertical_rate_noise_mps
        cap = model.config.vertical_rate_max_mps
        own = VerticalManoeuvres(noise).rate_schedule(self.vz_plan_mps[0], self.vertical_uniforms, self.vertical_normals[0])
        manoeuvres = intruder.vertical_manoeuvres(noise) if self.config.vertical != "separated" else VerticalManoeuvres(noise)
        intr = manoeuvres.rate_schedule(self.vz_plan_mps[1], self.vertical_uniforms, self.vertical_normals[1])
        own, intr = np.clip(own, -cap, cap), np.clip(intr, -cap, cap)
        h = np.empty((len(self.h0_m), self.n_steps + 1))
        h[:, 0] = self.h0_m
        h[:, 1:] = self.h0_m[:, None] + np.cumsum((intr - own) * model.config.dt_s, axis=1)
        return h, own, intr

    def intruder_banks(self, intruder: IntruderModel) -> np.ndarray:
        return intruder.bank_schedule(self.intruder_uniforms, self.intruder_normals)


def make_encounter_set(cfg: EncounterSetConfig, model: EncounterModel) -> EncounterSet:
    mc = model.config
    rng = np.random.default_rng(cfg.seed)
    n = cfg.n_encounters
    rows = []
    have = 0
    while have < n:
        m = max(2 * (n - have), 1024)
        v_own = rng.uniform(mc.speed_min_mps, mc.speed_max_mps, m)
        v_int = rng.uniform(mc.speed_min_mps, mc.speed_max_mps, m)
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
                        vrng.standard_normal((2, n, n_steps)), vrng.random((3, n, n_steps)))


def vertical_draw(cfg: EncounterSetConfig, mc, t_cpa_s: np.ndarray, duration_s: float, rng: np.random.Generator):
    """Initial relative altitude (N,) and planned vertical rates (2, N) of a set (its own
    generator, so the horizontal draws are those of the flat evaluator)."""
    n = len(t_cpa_s)
    h0, plan = np.zeros(n), np.zeros((2, n))
    if cfg.vertical == "converging":
        own = np.where(rng.random(n) < 0.5, 0.0, rng.uniform(-2.0, 2.0, n))
        rel = rng.choice([-1.0, 1.0], n) * rng.uniform(cfg.vz_min_mps, cfg.vz_max_mps, n)
        intr = np.clip(own + rel, -mc.vertical_rate_max_mps, mc.vertical_rate_max_mps)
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


@dataclass
class Rollout:
    min_separation_m: np.ndarray  # (N,)
    actions: np.ndarray  # (T, N) advisory codes
    total_reward: np.ndarray  # (N,) the paper's reward (coherence costs not included)
    states: np.ndarray | None = None  # (T + 1, N, 5) when recorded
    modes: np.ndarray | None = None  # (T + 1, N) advisory modes when recorded
    min_separation_los_m: np.ndarray | None = None  # (N,) closest horizontal approach within los_vertical_m
    min_horizontal_m: np.ndarray | None = None  # (N,) closest horizontal approach at any altitude


def _separations(model: EncounterModel, states: np.ndarray, h0, h1):
    """The closest horizontal approach of one period (straight relative segment) inside the
    NMAC and the loss-of-separation cylinders: (nmac sep, los sep), inf when never inside."""
    c = model.config
    x0, y0, dx, dy = model.relative_segment(states)
    dh = h1 - h0
    return (window_min_distance(x0, y0, dx, dy, h0, dh, c.nmac_vertical_m),
            window_min_distance(x0, y0, dx, dy, h0, dh, c.los_vertical_m))


def simulate(advisor: Advisor, model: EncounterModel, initial_states: np.ndarray, noise: np.ndarray,
             record: bool = False, chunk_size: int = 50_000, intruder_bank_deg: np.ndarray | None = None,
             vertical: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None) -> Rollout:
    """Fly every encounter closed loop from COC: advise (the advisor's rule, its mode
    carried from period to period), step the model with the given noise and the intruder's
    true bank in each period ((N, T), deg; None: straight). vertical: (h (N, T + 1), vz_own
    (N, T), vz_int (N, T)) from EncounterSet.vertical_profile (None: co-altitude, level); an
    altitude-aware advisor reads tau from them, and the separations are the cylinders'."""
    n = len(initial_states)
    n_steps = noise.shape[2]
    min_sep = np.empty(n)
    min_los = np.empty(n)
    min_horizontal = np.empty(n)
    actions = np.empty((n_steps, n), dtype=np.int8)
    total_reward = np.zeros(n)
    history = np.empty((n_steps + 1, n, STATE_DIM)) if record else None
    mode_history = np.empty((n_steps + 1, n), dtype=np.int8) if record else None
    for lo in range(0, n, chunk_size):
        hi = min(lo + chunk_size, n)
        states = np.asarray(initial_states[lo:hi], dtype=np.float64)
        modes = np.full(hi - lo, INITIAL_MODE, dtype=np.int64)
        sep = np.full(hi - lo, np.inf) if vertical is not None else states[:, RANGE].copy()
        los = sep.copy()
        horizontal = states[:, RANGE].copy()
        if record:
            history[0, lo:hi] = states
            mode_history[0, lo:hi] = modes
        for t in range(n_steps):
            tau = None
            if vertical is not None:
                h, vz_own, vz_int = vertical
                tau = advisor.tau_s(h[lo:hi, t], vz_own[lo:hi, t], vz_int[lo:hi, t])
                sep_t, los_t = _separations(model, states, h[lo:hi, t], h[lo:hi, t + 1])
            a, modes, _ = advisor.decide(states, modes, tau)
            intruder_bank = 0.0 if intruder_bank_deg is None else intruder_bank_deg[lo:hi, t]
            states, reward, r_sep, _ = model.transition(states, a, noise[0, lo:hi, t], noise[1, lo:hi, t],
                                                        noise[2, lo:hi, t], intruder_bank)
            if vertical is not None:
                np.minimum(sep, sep_t, out=sep)
                np.minimum(los, los_t, out=los)
            else:
                np.minimum(sep, r_sep, out=sep)
            np.minimum(horizontal, r_sep, out=horizontal)
            total_reward[lo:hi] += reward
            actions[t, lo:hi] = a
            if record:
                history[t + 1, lo:hi] = states
                mode_history[t + 1, lo:hi] = modes
        min_sep[lo:hi] = sep
        min_los[lo:hi] = los if vertical is not None else sep
        min_horizontal[lo:hi] = horizontal
    return Rollout(min_sep, actions, total_reward, history, mode_history, min_los, min_horizontal)


def intruder_view(states: np.ndarray) -> np.ndarray:
    """The relative state of the ownship seen from the intruder: same range, bearing
    theta + pi - psi, relative heading -psi, speeds swapped."""
    states = np.asarray(states, dtype=np.float64)
    view = np.empty_like(states)
    view[..., 0] = states[..., 0]
    view[..., 1] = wrap_angle(states[..., 1] + np.pi - states[..., 2])
    view[..., 2] = wrap_angle(-states[..., 2])
    view[..., 3] = states[..., 4]
    view[..., 4] = states[..., 3]
    return view


@dataclass
class PairRollout(Rollout):
    intruder_actions: np.ndarray | None = None  # (T, N) the intruder's advisories (equipped)
    own_xy_m: np.ndarray | None = None  # (T + 1, N, 2) when recorded
    intruder_xy_m: np.ndarray | None = None


def simulate_world(advisor: Advisor, model: EncounterModel, initial_states: np.ndarray, noise: np.ndarray,
                   intruder_normals: np.ndarray, intruder_advisor: Advisor | None = None,
                   intruder_bank_deg: np.ndarray | None = None, record: bool = False,
                   vertical: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None) -> PairRollout:
    """Both aircraft in the world frame (ENU; the ownship starts at the origin heading east):
    every period each aircraft that is equipped decides from its own relative state and its
    own mode, flies straight for dt and turns at the period's end by its true bank (the
    pilot model around its advisory, its noise: the ownship's noise[0], the intruder's
    intruder_normals), and both speeds take their step. Unequipped, the intruder banks
    intruder_bank_deg (None: straight). Agrees with `simulate` when the intruder is
    unequipped (tests/core/test_evaluate.py checks it). vertical as in `simulate`; the
    intruder's own view of it is h negated, the rates swapped."""
    c = model.config
    s0 = np.asarray(initial_states, dtype=np.float64)
    n, n_steps = len(s0), noise.shape[2]
    own = np.zeros((n, 2))
    own_heading = np.zeros(n)
    own_speed = s0[:, 3].copy()
    intr = s0[:, 0:1] * np.stack([np.cos(s0[:, 1]), np.sin(s0[:, 1])], axis=1)
    int_heading = s0[:, 2].copy()
    int_speed = s0[:, 4].copy()
    modes = np.full(n, INITIAL_MODE, dtype=np.int64)
    int_modes = np.full(n, INITIAL_MODE, dtype=np.int64)
    sep = s0[:, RANGE].copy() if vertical is None else np.full(n, np.inf)
    los = sep.copy()
    horizontal = s0[:, RANGE].copy()
    actions = np.empty((n_steps, n), dtype=np.int8)
    int_actions = np.full((n_steps, n), COC, dtype=np.int8)
    total_reward = np.zeros(n)
    history = np.empty((n_steps + 1, n, STATE_DIM)) if record else None
    mode_history = np.empty((n_steps + 1, n), dtype=np.int8) if record else None
    own_xy = np.empty((n_steps + 1, n, 2)) if record else None
    int_xy = np.empty((n_steps + 1, n, 2)) if record else None
    for t in range(n_steps + 1):
        states = relative_state(own, own_heading, own_speed, intr, int_heading, int_speed)
        if record:
            history[t], mode_history[t], own_xy[t], int_xy[t] = states, modes, own, intr
        if t == n_steps:
            break
        tau = tau_int = None
        if vertical is not None:
            h, vz_own, vz_int = vertical
            tau = advisor.tau_s(h[:, t], vz_own[:, t], vz_int[:, t])
            if intruder_advisor is not None:
                tau_int = intruder_advisor.tau_s(-h[:, t], vz_int[:, t], vz_own[:, t])
            sep_t, los_t = _separations(model, states, h[:, t], h[:, t + 1])
            np.minimum(sep, sep_t, out=sep)
            np.minimum(los, los_t, out=los)
        a, modes, _ = advisor.decide(states, modes, tau)
        if intruder_advisor is not None:
            a_int, int_modes, _ = intruder_advisor.decide(intruder_view(states), int_modes, tau_int)
            int_actions[t] = a_int
            int_bank = model.true_bank_deg(a_int, intruder_normals[:, t])
        else:
            int_bank = 0.0 if intruder_bank_deg is None else intruder_bank_deg[:, t]
        own_v = own_speed[:, None] * np.stack([np.cos(own_heading), np.sin(own_heading)], axis=1)
        int_v = int_speed[:, None] * np.stack([np.cos(int_heading), np.sin(int_heading)], axis=1)
        d0 = intr - own
        dd = (int_v - own_v) * c.dt_s
        r_sep = segment_min_distance(d0[:, 0], d0[:, 1], dd[:, 0], dd[:, 1])
        if vertical is None:
            np.minimum(sep, r_sep, out=sep)
        np.minimum(horizontal, r_sep, out=horizontal)
        total_reward += model.reward(r_sep, a)
        actions[t] = a
        own = own + own_v * c.dt_s
        intr = intr + int_v * c.dt_s
        own_heading = wrap_angle(own_heading + model.heading_change_rad(model.true_bank_deg(a, noise[0, :, t]), own_speed))
        int_heading = wrap_angle(int_heading + model.intruder_turn_rad(int_bank, int_speed))
        own_speed = model.clip_speed(own_speed + c.speed_noise_mps * noise[1, :, t])
        int_speed = model.clip_speed(int_speed + c.speed_noise_mps * noise[2, :, t])
    return PairRollout(sep, actions, total_reward, history, mode_history, los if vertical is not None else sep,
                       horizontal, int_actions, own_xy, int_xy)


def fly(advisor: Advisor, model: EncounterModel, encounters: "EncounterSet", intruder: IntruderModel,
        intruder_advisor: Advisor | None = None) -> Rollout:
    """One policy against one intruder model on a set: the relative simulation for an
    unequipped intruder, the world-frame one for an equipped intruder (its advisor given)."""
    vertical = encounters.vertical_profile(intruder, model) if encounters.h0_m is not None else None
    if intruder.kind == "equipped":
        if intruder_advisor is None:
            raise ValueError("an equipped intruder needs its advisor")
        return simulate_world(advisor, model, encounters.initial_states, encounters.noise,
                              encounters.intruder_normals, intruder_advisor, vertical=vertical)
    banks = None if intruder.kind == "straight" else encounters.intruder_banks(intruder)
    return simulate(advisor, model, encounters.initial_states, encounters.noise, intruder_bank_deg=banks,
                    vertical=vertical)


def alert_statistics(actions: np.ndarray) -> dict[str, np.ndarray]:
    """Per-encounter alert metrics from (T, N) advisory codes (T periods, N encounters):
    alerted (any alert), onsets (COC -> alert transitions, the first period counting as after
    COC), alert_periods, reversals (count of turns against the last turn sense), reversal
    (at least one). The one definition the evaluator and the encounter monitor use."""
    actions = np.asarray(actions)
    if actions.ndim == 1:
        actions = actions[:, None]
    alert = IS_ALERT[actions]
    onset = alert.copy()
    onset[1:] &= ~alert[:-1]
    sense = TURN_SENSE[actions]
    last = np.zeros(actions.shape[1], dtype=np.int8)
    reversals = np.zeros(actions.shape[1], dtype=np.int64)
    for t in range(actions.shape[0]):
        s = sense[t]
        reversals += (s != 0) & (last != 0) & (s != last)
        last = np.where(s != 0, s, last)
    return {"alerted": alert.any(axis=0), "onsets": onset.sum(axis=0), "alert_periods": alert.sum(axis=0),
            "reversals": reversals, "reversal": reversals > 0}


def summarize(rollout: Rollout, model: EncounterModel) -> dict[str, float]:
    stats = alert_statistics(rollout.actions)
    sep = rollout.min_separation_m
    horizontal = sep if rollout.min_horizontal_m is None else rollout.min_horizontal_m
    return {
        "encounters": int(len(sep)),
        "p_nmac": float(np.mean(sep < model.config.nmac_m)),
        "p_los": float(np.mean((sep if rollout.min_separation_los_m is None else rollout.min_separation_los_m)
                               < model.config.r_min_m)),
        "alert_rate": float(np.mean(stats["alerted"])),
        "alerts_per_encounter": float(np.mean(stats["onsets"])),
        "reversal_rate": float(np.mean(stats["reversal"])),
        "mean_alert_duration_s": (float(stats["alert_periods"].sum() / stats["onsets"].sum() * model.config.dt_s)
                                  if stats["onsets"].sum() else 0.0),
        "mean_min_separation_m": float(np.mean(horizontal)),
        "median_min_separation_m": float(np.median(horizontal)),
        "mean_total_reward": float(np.mean(rollout.total_reward)),
        "advisory_share": [float(v) for v in np.bincount(rollout.actions.ravel(), minlength=NUM_ACTIONS)
                           / rollout.actions.size],
    }


GEOMETRY_CLASSES = {"head_on": (135.0, 180.0), "crossing": (45.0, 135.0), "overtaking": (0.0, 45.0)}
"""Conflict geometry by the initial relative heading |psi| (deg)."""


def geometry_classes(initial_states: np.ndarray) -> dict[str, np.ndarray]:
    """Masks of the encounters in each geometry class (GEOMETRY_CLASSES)."""
    psi = np.degrees(np.abs(wrap_angle(np.asarray(initial_states)[:, 2])))
    return {name: (psi >= lo) & ((psi < hi) | (hi == 180.0)) for name, (lo, hi) in GEOMETRY_CLASSES.items()}


def by_geometry(rollout: "Rollout", initial_states: np.ndarray, nmac_m: float) -> dict[str, dict]:
    stats = alert_statistics(rollout.actions)
    out = {}
    for name, mask in geometry_classes(initial_states).items():
        n = int(mask.sum())
        out[name] = {"encounters": n,
                     "p_nmac": float(np.mean(rollout.min_separation_m[mask] < nmac_m)) if n else None,
                     "reversal_rate": float(np.mean(stats["reversal"][mask])) if n else None}
    return out


def paired_nmac_test(sep_a: np.ndarray, sep_b: np.ndarray, nmac_m: float) -> dict:
    """McNemar's test of two policies flown on the same encounters and noise: NMACs only
    one of them had (discordant pairs) decide whether their NMAC rates differ."""
    a, b = sep_a < nmac_m, sep_b < nmac_m
    only_a, only_b = int(np.sum(a & ~b)), int(np.sum(b & ~a))
    n = only_a + only_b
    z = (only_a - only_b) / math.sqrt(n) if n else 0.0
    p_value = math.erfc(abs(z) / math.sqrt(2.0))
    return {"nmac_a": int(a.sum()), "nmac_b": int(b.sum()), "only_a": only_a, "only_b": only_b,
            "z": round(z, 3), "p_value": p_value, "significant_5pct": bool(p_value < 0.05)}


def _ratio(value: float, reference: float) -> float | None:
    return None if reference == 0 else value / reference


def evaluate_policies(advisors: list[Advisor], model: EncounterModel, sets: list[EncounterSetConfig],
                      intruders: list[IntruderModel] | None = None,
                      intruder_advisors: dict[str, Advisor] | None = None) -> dict:
    """Compare advisors on the same encounter sets, against each intruder model on the same
    encounters and noise; COC is always included as reference (against an equipped intruder
    the reference is the unequipped pair: both aircraft COC). report["policies"] and
    report["paired_nmac"] hold the first intruder model's figures (the straight intruder by
    default), report["intruder_models"] every model's. intruder_advisors: the advisors of
    equipped intruders whose policy is a file, by that IntruderModel.policy."""
    from .policy import CocPolicy

    intruders = intruders or [IntruderModel()]
    coc = Advisor(CocPolicy(model.config))
    policies = list(advisors)
    if not any(p.name == "COC" for p in policies):
        policies = [coc] + policies
    report = {"model_config": model.config.to_dict(),
              "sets": {s.name: dataclasses.asdict(s) for s in sets}, "intruder_models": {}}
    encounter_sets = [make_encounter_set(set_cfg, model) for set_cfg in sets]
    for intruder in intruders:
        per_model = {"intruder": dataclasses.asdict(intruder), "policies": {}, "paired_nmac": {}}
        for set_cfg, encounters in zip(sets, encounter_sets):
            separations = {}
            for policy in policies:
                other = None
                if intruder.kind == "equipped":
                    if policy.name == "COC" or intruder.policy == "same":
                        other = policy
                    else:
                        other = (intruder_advisors or {}).get(intruder.policy)
                        if other is None:
                            raise ValueError(f"no advisor given for the equipped intruder's policy {intruder.policy}")
                rollout = fly(policy, model, encounters, intruder, other)
                separations[policy.name] = rollout.min_separation_m
                summary = summarize(rollout, model)
                summary["coherent"] = policy.space.kind == "coherent"
                summary["coc_margin"] = policy.coc_margin
                if set_cfg.role == "conflict":
                    summary["by_geometry"] = by_geometry(rollout, encounters.initial_states, model.config.nmac_m)
                if isinstance(rollout, PairRollout) and intruder.kind == "equipped":
                    both = np.concatenate([rollout.actions, rollout.intruder_actions], axis=1)
                    stats = alert_statistics(both)
                    summary["pair_reversal_rate"] = float(np.mean(stats["reversal"].reshape(2, -1).any(axis=0)))
                    summary["intruder_reversal_rate"] = float(np.mean(stats["reversal"][len(rollout.actions[0]):]))
                per_model["policies"].setdefault(policy.name, {})[set_cfg.name] = summary
            if set_cfg.name == "conflict":
                names = [p.name for p in policies if p.name != "COC"]
                for i, a in enumerate(names):
                    for b in names[i + 1:]:
                        per_model["paired_nmac"][f"{a} vs {b}"] = paired_nmac_test(
                            separations[a], separations[b], model.config.nmac_m)
        reference = per_model["policies"]["COC"]
        roles = {c.name: c.role for c in sets}
        for name, per_set in per_model["policies"].items():
            for set_name, figures in per_set.items():
                if roles[set_name] == "nuisance":
                    figures["false_alert_rate"] = figures["alert_rate"]
                    continue
                ref = reference[set_name]
                figures["nmac_risk_ratio"] = _ratio(figures["p_nmac"], ref["p_nmac"])
                figures["los_risk_ratio"] = _ratio(figures["p_los"], ref["p_los"])
                for geometry, by in figures.get("by_geometry", {}).items():
                    ref_g = ref["by_geometry"][geometry]["p_nmac"]
                    by["nmac_risk_ratio"] = None if by["p_nmac"] is None or not ref_g else by["p_nmac"] / ref_g
        report["intruder_models"][intruder.name] = per_model
    first = report["intruder_models"][intruders[0].name]
    report["policies"] = first["policies"]
    report["paired_nmac"] = first["paired_nmac"]
    return report


def format_report(report: dict) -> str:
    names = list(report["policies"])
    rows = [("P(NMAC)", "conflict", "p_nmac", "{:.4f}"),
            ("NMAC risk ratio", "conflict", "nmac_risk_ratio", "{:.4f}"),
            ("P(sep < r_min)", "conflict", "p_los", "{:.4f}"),
            ("LoS risk ratio", "conflict", "los_risk_ratio", "{:.4f}"),
            ("alert rate", "conflict", "alert_rate", "{:.3f}"),
            ("alerts / encounter", "conflict", "alerts_per_encounter", "{:.2f}"),
            ("mean alert length (s)", "conflict", "mean_alert_duration_s", "{:.1f}"),
            ("reversal rate", "conflict", "reversal_rate", "{:.3f}"),
            ("mean min sep (m)", "conflict", "mean_min_separation_m", "{:.0f}"),
            ("false-alert rate", "benign", "false_alert_rate", "{:.3f}"),
            ("benign P(NMAC)", "benign", "p_nmac", "{:.4f}"),
            ("vertical conflict NMAC RR", "vertical_conflict", "nmac_risk_ratio", "{:.4f}"),
            ("vertical conflict revers.", "vertical_conflict", "reversal_rate", "{:.3f}"),
            ("vert. separated alerts", "vertically_separated", "false_alert_rate", "{:.3f}")]
    present = {k for per in report["policies"].values() for k in per}
    rows = [r for r in rows if r[1] in present]
    width = max(12, *(len(n) for n in names))
    lines = ["metric".ljust(22) + " | " + " | ".join(n.rjust(width) for n in names)]
    lines.append("-" * len(lines[0]))
    for label, set_name, key, fmt in rows:
        cells = []
        for n in names:
            value = report["policies"][n].get(set_name, {}).get(key)
            cells.append(("n/a" if value is None else fmt.format(value)).rjust(width))
        lines.append(label.ljust(22) + " | " + " | ".join(cells))
    models = report.get("intruder_models", {})
    if len(models) > 1:
        lines += ["", "against each intruder model (conflict set: NMAC risk ratio / reversal rate / alerts per "
                  "conflict; benign set: false-alert rate)"]
        head = "intruder model".ljust(22) + " | " + " | ".join(n.rjust(width + 12) for n in names if n != "COC")
        lines += [head, "-" * len(head)]
        for model_name, per_model in models.items():
            cells = []
            for n in names:
                if n == "COC":
                    continue
                conflict = per_model["policies"][n].get("conflict", {})
                benign = per_model["policies"][n].get("benign", {})
                rr = conflict.get("nmac_risk_ratio")
                cells.append((f"{'n/a' if rr is None else f'{rr:.3f}'} / {conflict.get('reversal_rate', 0):.3f} / "
                              f"{conflict.get('alerts_per_encounter', 0):.2f} ; "
                              f"{benign.get('false_alert_rate', float('nan')):.3f}").rjust(width + 12))
            lines.append(model_name.ljust(22) + " | " + " | ".join(cells))
    return "\n".join(lines)
