"""Coherent advisories: the advisory mode, its transition, the cost table and the decision rule.

The paper's MDP has no memory of the advisory in force, so nothing in it can price
changing that advisory: its policies flicker and reverse. As in ACAS Xu and HorizontalCAS,
the coherent model adds the *mode* to the state: the advisory in force and the last turn
sense of the encounter (STRAIGHT and COC carry no sense of their own, so a reversal through
them is still seen). Ten modes cover it:

    RIGHT_20, RIGHT_10, LEFT_10, LEFT_20              (sense implied by the advisory)
    STRAIGHT and COC, each with last sense none, left or right

Kinematics do not depend on the mode, so the Q-value of advisory a in mode p splits as

    Q(s, p, a) = R_c[p, a] + G(s, m(p, a))

with m(p, a) the next mode and R_c the coherence rewards (minus the costs of alerting,
reversing, strengthening and weakening). A policy therefore holds G: one value per state
and next mode (10 outputs). The memoryless (paper) policy is the special case of 6 outputs,
one per advisory, and no coherence rewards.

`Advisor` is the one decision rule every part calls (evaluator, scenario runner, acas-sim,
plots, advisory node): policy values, fusion over intruders, coherence rewards added once,
the online costs (the COC margin, the reversal margin), COC beyond the modelled range, and
the mode update.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from .actions import (ACTION_NAMES, BANK_MEAN_DEG, COC, MIRROR_ACTION, NUM_ACTIONS, PSI, RANGE, STATE_DIM, STRAIGHT, THETA, TURN_SENSE,
                      V_INT, V_OWN)
from .vertical import vertical_tau_one_s, vertical_tau_s

SENSE_NONE, SENSE_LEFT, SENSE_RIGHT = 0, 1, -1
SCALAR_TAU_UP_TO = 64
"""Up to this many intruders Advisor.tau_s computes tau per element in Python (an advisory cycle)."""
FUSED_ROWS_UP_TO = 64
"""Up to this many intruders Advisor.decide_fused gates, bands and clips them per row in Python
(an advisory cycle), beyond with arrays: the same decision."""
SENSE_NAMES = {SENSE_NONE: "none", SENSE_LEFT: "left", SENSE_RIGHT: "right"}

MODES: tuple[tuple[int, int], ...] = (
    (0, SENSE_RIGHT),  # RIGHT_20
    (1, SENSE_RIGHT),  # RIGHT_10
    (STRAIGHT, SENSE_NONE), (STRAIGHT, SENSE_LEFT), (STRAIGHT, SENSE_RIGHT),
    (3, SENSE_LEFT),  # LEFT_10
    (4, SENSE_LEFT),  # LEFT_20
    (COC, SENSE_NONE), (COC, SENSE_LEFT), (COC, SENSE_RIGHT),
)
"""(advisory in force, last turn sense) of each mode; the index is the mode code."""

NUM_MODES = len(MODES)
MODE_ADVISORY = np.array([a for a, _ in MODES], dtype=np.int64)
MODE_SENSE = np.array([s for _, s in MODES], dtype=np.int64)
MODE_NAMES: tuple[str, ...] = tuple(
    ACTION_NAMES[a] if TURN_SENSE[a] != 0 else f"{ACTION_NAMES[a]}/{SENSE_NAMES[s]}" for a, s in MODES)
INITIAL_MODE = MODES.index((COC, SENSE_NONE))
"""The mode of an aircraft with no intruder in range: COC, no sense yet."""
MIRROR_MODE = np.array([MODES.index((int(MIRROR_ACTION[a]), -int(s))) for a, s in MODES], dtype=np.int64)
"""The mode seen in a left/right mirror (RIGHT_20 <-> LEFT_20, STRAIGHT/left <-> STRAIGHT/right, ...)."""

# MODE_LOOKUP[advisory, sense + 1]: the mode of an (advisory, last sense) pair; a turning
# advisory implies its own sense whatever sense is given with it.
MODE_LOOKUP = np.empty((NUM_ACTIONS, 3), dtype=np.int64)
for _a in range(NUM_ACTIONS):
    for _s in (SENSE_RIGHT, SENSE_NONE, SENSE_LEFT):
        _sense = TURN_SENSE[_a] if TURN_SENSE[_a] != 0 else _s
        MODE_LOOKUP[_a, _s + 1] = MODES.index((_a, int(_sense)))

# NEXT_MODE[p, a]: the mode after issuing advisory a in mode p.
NEXT_MODE = np.array([[MODE_LOOKUP[a, MODE_SENSE[p] + 1] for a in range(NUM_ACTIONS)] for p in range(NUM_MODES)],
                     dtype=np.int64)


def mode_of(prev_advisory, last_sense) -> np.ndarray:
    """Mode codes of (advisory in force 0-5, last sense +1 left / -1 right / 0 none) pairs."""
    prev = np.asarray(prev_advisory, dtype=np.int64)
    sense = np.asarray(last_sense, dtype=np.int64)
    if np.any((prev < 0) | (prev >= NUM_ACTIONS)):
        raise ValueError(f"prev_advisory must be an advisory code 0-{NUM_ACTIONS - 1}, got {prev}")
    if np.any((sense < -1) | (sense > 1)):
        raise ValueError(f"last_sense must be +1 (left), -1 (right) or 0 (none), got {sense}")
    return MODE_LOOKUP[prev, sense + 1]


def mode_by_name(name: str) -> int:
    """A mode from its name (`COC/none`, `LEFT_10`, ...); case-insensitive."""
    for i, n in enumerate(MODE_NAMES):
        if n.lower() == str(name).strip().lower():
            return i
    raise ValueError(f"unknown mode {name!r}; expected one of {', '.join(MODE_NAMES)}")


@dataclass(frozen=True)
class CoherenceCosts:
    """Costs, in reward units per advisory period, charged when an advisory is issued in a
    mode (on top of the paper's reward). They make alerts coherent: one alert per conflict,
    no reversals, few changes of strength."""

    reversal: float = 1.0
    """Issuing a turn against the encounter's last turn sense."""
    alert_onset: float = 1.0
    """Issuing any alert while COC is in force."""
    strengthen: float = 0.01
    """Alert to a stronger alert of the same sense (STRAIGHT to a turn included)."""
    weaken: float = 0.005
    """Alert to a weaker alert of the same sense (a turn to STRAIGHT included)."""
    coc_reward: float = 0.03
    """Reward for issuing COC (shortens alerts that linger after closest approach)."""

    def __post_init__(self) -> None:
        bad = [f"{f.name} must be >= 0 (got {getattr(self, f.name)})" for f in dataclasses.fields(self)
               if not getattr(self, f.name) >= 0]
        if bad:
            raise ValueError("invalid coherence costs: " + "; ".join(bad))

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, values: dict) -> "CoherenceCosts":
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ValueError(f"unknown coherence cost field(s): {', '.join(unknown)}")
        return cls(**{k: float(v) for k, v in values.items()})

    def reward_table(self) -> np.ndarray:
        """R_c[p, a] (NUM_MODES, 6): minus the costs of issuing a in mode p."""
        r = np.zeros((NUM_MODES, NUM_ACTIONS))
        strength = np.abs(BANK_MEAN_DEG)
        for p, (prev, last_sense) in enumerate(MODES):
            for a in range(NUM_ACTIONS):
                if a == COC:
                    r[p, a] += self.coc_reward
                    continue
                sense = TURN_SENSE[a]
                if sense != 0 and last_sense != 0 and sense != last_sense:
                    r[p, a] -= self.reversal
                elif prev == COC:
                    pass
                elif strength[a] > strength[prev]:
                    r[p, a] -= self.strengthen
                elif strength[a] < strength[prev]:
                    r[p, a] -= self.weaken
                if prev == COC:
                    r[p, a] -= self.alert_onset
        return r


POLICY_KINDS = ("coherent", "memoryless")


@dataclass(frozen=True)
class OutputSpace:
    """How a policy's outputs G(s, .) make Q(s, p, a) = rewards[p, a] + G(s, column[p, a])."""

    kind: str
    column: np.ndarray  # (NUM_MODES, 6) int64
    rewards: np.ndarray  # (NUM_MODES, 6) float64
    costs: CoherenceCosts | None

    @property
    def n_outputs(self) -> int:
        return NUM_MODES if self.kind == "coherent" else NUM_ACTIONS

    @property
    def output_names(self) -> tuple[str, ...]:
        return MODE_NAMES if self.kind == "coherent" else ACTION_NAMES

    @property
    def mirror(self) -> np.ndarray:
        """The outputs of a mirrored state: G(mirror s, .) = G(s, .)[mirror] (the model is
        left/right symmetric): the modes' mirror, or the advisories'."""
        return MIRROR_MODE.copy() if self.kind == "coherent" else MIRROR_ACTION.copy()

    def q_from_values(self, values: np.ndarray, modes) -> np.ndarray:
        """Q (N, 6) from policy outputs (N, n_outputs) in modes (N,) (or one mode for all)."""
        values = np.asarray(values, dtype=np.float64).reshape(-1, self.n_outputs)
        modes = np.broadcast_to(np.asarray(modes, dtype=np.int64), values.shape[:1])
        return self.rewards[modes] + np.take_along_axis(values, self.column[modes], axis=1)

    def q_map(self, mode: int) -> tuple[np.ndarray, np.ndarray]:
        """Q(s, mode, .) as a linear map of the outputs y: (matrix (6, n_outputs), offset (6,)),
        Q = matrix @ y + offset (exports and the verifier fold it into the last layer)."""
        matrix = np.zeros((NUM_ACTIONS, self.n_outputs))
        matrix[np.arange(NUM_ACTIONS), self.column[mode]] = 1.0
        return matrix, self.rewards[mode].copy()

    def metadata(self) -> dict:
        out = {"kind": self.kind, "names": list(self.output_names)}
        if self.costs is not None:
            out["costs"] = self.costs.to_dict()
            out["modes"] = [{"code": i, "name": n, "advisory": int(MODE_ADVISORY[i]), "last_sense": int(MODE_SENSE[i])}
                            for i, n in enumerate(MODE_NAMES)]
        return out


def output_space(kind: str = "memoryless", costs: CoherenceCosts | None = None) -> OutputSpace:
    if kind == "memoryless":
        return OutputSpace("memoryless", np.tile(np.arange(NUM_ACTIONS), (NUM_MODES, 1)),
                           np.zeros((NUM_MODES, NUM_ACTIONS)), None)
    if kind == "coherent":
        costs = costs or CoherenceCosts()
        return OutputSpace("coherent", NEXT_MODE.copy(), costs.reward_table(), costs)
    raise ValueError(f"unknown policy kind {kind!r}; expected one of {POLICY_KINDS}")


def output_space_from_metadata(outputs: dict | None, source: str = "policy file") -> OutputSpace:
    """The output space a policy file records (files without the record are memoryless)."""
    if not outputs:
        return output_space("memoryless")
    kind = outputs.get("kind")
    if kind == "memoryless":
        return output_space("memoryless")
    if kind == "coherent":
        if list(outputs.get("names", [])) != list(MODE_NAMES):
            raise ValueError(f"{source}: mode order {outputs.get('names')} does not match this code's "
                             f"{list(MODE_NAMES)}")
        return output_space("coherent", CoherenceCosts.from_dict(outputs.get("costs", {})))
    raise ValueError(f"{source}: unknown policy kind {kind!r}; expected one of {POLICY_KINDS}")


DEFAULT_COC_MARGIN = {"coherent": 0.0, "memoryless": 0.08}
"""Online cost in favour of COC by policy kind: an alert is issued only when it beats COC by
more than this many Q units. The memoryless policy needs it against nuisance alerts (chosen
on a tuning set, seed 999); the coherent policy prices alerting in its costs already."""

DEFAULT_REVERSAL_MARGIN = 0.0
"""The online cost against a reversal of a policy that records none: the policy's own costs
alone. A coherent policy may be flown with a `reversal_margin`: a turn against the encounter's
last turn sense is then charged that many Q units on top of the reversal cost the policy was
made with (ACAS X's online costs). A network records the margin chosen with it in its weights
file (`decision_rule.reversal_margin`, policy_reversal_margin), and every tool flies it with
that one unless told otherwise: the shipped network of both intruder kinds records 0.25, which
takes its reversals per drone conflict from 0.011 to 0.006 with no NMAC measurably added
(docs/results.md, "The network of both kinds as the default"). On the network of before, 1.0
took them from 0.019 to 0.006 but let through 6 % more NMACs against straight and randomly
turning drones ("Reversals: an online cost against them"): a reversal is also how a policy
answers an intruder that turns."""


def policy_reversal_margin(policy) -> float:
    """The reversal margin a policy is flown with unless told otherwise: the one its weights
    file records (a banded policy: its main band's), else DEFAULT_REVERSAL_MARGIN."""
    recorded = getattr(policy, "default_reversal_margin", None)
    return DEFAULT_REVERSAL_MARGIN if recorded is None else float(recorded)


def online_costs(coc_margin: float, reversal_margin: float) -> np.ndarray:
    """(NUM_MODES, 6): the decision rule's online costs, added to Q(s, p, a): coc_margin on COC
    in every mode, minus reversal_margin on a turn against mode p's last turn sense."""
    costs = np.zeros((NUM_MODES, NUM_ACTIONS))
    costs[:, COC] = coc_margin
    sense = TURN_SENSE[np.arange(NUM_ACTIONS)]
    against = (sense[None, :] != 0) & (MODE_SENSE[:, None] != 0) & (sense[None, :] != MODE_SENSE[:, None])
    costs[against] -= reversal_margin
    return costs


FUSION_MODES = ("max_sum", "max_min")


def fuse(values: np.ndarray, mode: str) -> np.ndarray:
    """Fuse per-intruder rows (K, n) into one row (n,): sum (Ong and Kochenderfer) or min."""
    values = np.asarray(values, dtype=np.float64)
    if mode == "max_sum":
        return values.sum(axis=0)
    if mode == "max_min":
        return values.min(axis=0)
    raise ValueError(f"unknown fusion mode {mode!r}; expected one of {FUSION_MODES}")


class Advisor:
    """The decision rule: a policy, its output space, the online COC margin and the mode.

    `decide` serves many single-intruder encounters at once (the evaluator); `decide_fused`
    serves one ownship against several intruders (the node, scenarios). Both reduce to the
    same `_choose`, so the two cannot disagree.
    """

    def __init__(self, policy, coc_margin: float | None = None, fusion: str = "max_sum",
                 name: str | None = None, reversal_margin: float | None = None):
        self.policy = policy
        self.name = name or policy.name
        self.space: OutputSpace = policy.output_space
        mc = policy.model_config
        self.range_max_m = float(mc.range_max_m)
        self.own_speed_mps = mc.own_speed_range_mps
        self.intruder_speed_mps = mc.intruder_speed_range_mps
        self.accepted_intruder_speed_mps = mc.accepted_speed_range("intruder")
        self._band_of = getattr(policy, "band_index", None)
        """A banded policy's band per intruder speed (each band has its own modelled range)."""
        self._band_range_m = getattr(policy, "band_range_max_m", None)
        self.coc_margin = DEFAULT_COC_MARGIN[self.space.kind] if coc_margin is None else float(coc_margin)
        if not self.coc_margin >= 0:
            raise ValueError(f"coc_margin must be >= 0 (got {coc_margin})")
        if fusion not in FUSION_MODES:
            raise ValueError(f"unknown fusion mode {fusion!r}; expected one of {FUSION_MODES}")
        self.fusion = fusion
        self.reversal_margin = policy_reversal_margin(policy) if reversal_margin is None else float(reversal_margin)
        if not self.reversal_margin >= 0:
            raise ValueError(f"reversal_margin must be >= 0 (got {reversal_margin})")
        if self.reversal_margin and self.space.kind != "coherent":
            raise ValueError(f"reversal_margin {self.reversal_margin:g}: a {self.space.kind} policy has no advisory "
                             "mode to reverse against; only 0")
        self._margin = online_costs(self.coc_margin, self.reversal_margin)
        """(NUM_MODES, 6): the online costs added to Q(s, p, .) in each mode p."""
        self._margin_no_reversal = online_costs(self.coc_margin, 0.0)
        self._reversal_band = getattr(policy, "main_band", None)
        """A banded policy's reversal margin is its main band's (the network, whose fit reverses
        more often than the tables it was distilled from): charged when every intruder answered
        is that band's; None: every intruder."""
        # what decide_fused's per-row path reads: the policy of each band (one for a plain
        # policy), each band's modelled range and speeds
        if self._band_of is None:
            self._row_bands = [(policy, self.range_max_m, None, None)]
        else:
            self._row_bands = [(p, float(r), p.model_config.intruder_speed_range_mps, p.model_config.own_speed_range_mps)
                               for p, r in zip(policy.bands, self._band_range_m.tolist())]
            self._band_index_one = policy.band_index_one

    @property
    def model_config(self):
        return self.policy.model_config

    def margin_in(self, mode: int) -> np.ndarray:
        """The online costs (COC margin, reversal margin) as the (6,) vector added to Q in mode
        (a banded policy: against intruders of its main band)."""
        return self._margin[int(mode)].copy()

    def _fused_online(self, mode: int, all_main: bool) -> np.ndarray:
        """The online costs of a fused decision in mode: the reversal margin only when every
        intruder answered is of the main band (or the policy is not banded)."""
        return self._margin[mode] if all_main or self._reversal_band is None else self._margin_no_reversal[mode]

    def _online(self, modes, bands) -> np.ndarray:
        """The online costs of rows in modes whose intruders are of bands (None: not banded)."""
        if bands is None or self._reversal_band is None:
            return self._margin[modes]
        main = np.asarray(bands) == self._reversal_band
        return np.where(main[..., None], self._margin[modes], self._margin_no_reversal[modes])

    @property
    def vertical(self) -> bool:
        """The policy is altitude-aware: it reads tau, and an intruder beyond its vertical
        horizon (tau > tau_max_s) is no threat."""
        return bool(getattr(self.policy, "vertical", False))

    def tau_s(self, h_m, vz_own_mps, vz_int_mps):
        """tau of intruders at relative altitude h_m (intruder minus ownship, m) and vertical
        rates (m/s, up) by this policy's vertical threshold; None for a 2-D policy (it has no
        vertical input: every intruder is co-altitude to it)."""
        if not self.vertical:
            return None
        threshold_m = self.model_config.vertical_threshold_m
        if isinstance(h_m, list):  # a cycle's rows (decision_rows_at): a list back, vz_own one rate or a list
            vz_own = vz_own_mps if isinstance(vz_own_mps, list) else [float(vz_own_mps)] * len(h_m)
            return [vertical_tau_one_s(h, vo, vi, threshold_m) for h, vo, vi in zip(h_m, vz_own, vz_int_mps)]
        if isinstance(h_m, np.ndarray) and h_m.ndim == 1 and len(h_m) <= SCALAR_TAU_UP_TO:
            # a cycle's few intruders: per element in Python, the same values (vertical_tau_one_s)
            vz_own = np.broadcast_to(vz_own_mps, h_m.shape).tolist()
            vz_int = np.broadcast_to(vz_int_mps, h_m.shape).tolist()
            return np.array([vertical_tau_one_s(h, vo, vi, threshold_m)
                             for h, vo, vi in zip(h_m.tolist(), vz_own, vz_int)], dtype=np.float64)
        return vertical_tau_s(h_m, vz_own_mps, vz_int_mps, threshold_m)

    def threat(self, states: np.ndarray, tau_s=None) -> np.ndarray:
        """Which intruders the policy answers: inside the modelled range, at a speed it accepts
        (its envelope and the node's default tolerance: a faster or slower track is one the node
        does not use), and for a 3-D policy within its vertical horizon (tau None: co-altitude,
        every intruder)."""
        return self._threat(np.asarray(states), tau_s)[0]

    def _threat(self, states: np.ndarray, tau_s):
        """(threat (N,), the band of each intruder for a banded policy, else None)."""
        lo, hi = self.accepted_intruder_speed_mps
        v_int = states[:, V_INT]
        band = None if self._band_of is None else self._band_of(v_int)
        range_max = self.range_max_m if band is None else self._band_range_m[band]
        inside = (states[:, RANGE] <= range_max) & (v_int >= lo) & (v_int <= hi)
        if self.vertical and tau_s is not None:
            tau = np.asarray(tau_s, dtype=np.float64)
            inside &= (tau <= self.model_config.tau_max_s) | np.isnan(tau)  # NaN: co-altitude
        return inside, band

    @property
    def kind_belief(self):
        """The policy's belief over the intruder's kind (core.kind_belief.KindBelief) when its
        values depend on it (a QMDP over the kind, mixed per intruder); else None."""
        return getattr(self.policy, "kind_belief", None)

    def q_values(self, states: np.ndarray, modes, tau_s=None, kind_share=None) -> np.ndarray:
        """Q(s, p, .) (N, 6) with the coherence rewards and the online costs, one intruder per
        row; kind_share (N,): each intruder's belief that it flies straight, for a policy with a
        kind_belief (None: its prior)."""
        states = np.asarray(states, dtype=np.float64).reshape(-1, STATE_DIM)
        modes = np.broadcast_to(np.asarray(modes, dtype=np.int64), states.shape[:1])
        bands = None if self._band_of is None else self._band_of(states[:, V_INT])
        values = self._values(states, tau_s, bands, kind_share)
        return self.space.q_from_values(values, modes) + self._online(modes, bands)

    def _values(self, states: np.ndarray, tau_s, band=None, kind_share=None) -> np.ndarray:
        # speeds just outside the envelope are answered as its edge (as the node clamps them);
        # a banded policy's band of each intruder is the same before and after the clamp
        states = np.array(states, dtype=np.float64)
        np.clip(states[:, V_OWN], *self.own_speed_mps, out=states[:, V_OWN])
        np.clip(states[:, V_INT], *self.intruder_speed_mps, out=states[:, V_INT])
        if band is not None:
            if kind_share is not None and self.kind_belief is not None:
                return self.policy.values(states, tau_s, band=band, kind_share=kind_share)
            return self.policy.values(states, tau_s, band=band)
        if kind_share is not None and self.kind_belief is not None:
            return self.policy.values(states, tau_s, kind_share=kind_share)
        # a 2-D policy (any object with values(states)) is asked about the horizontal state only
        return self.policy.values(states, tau_s) if self.vertical else self.policy.values(states)

    def _choose(self, q: np.ndarray, modes: np.ndarray, in_range: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        codes = np.where(in_range, np.argmax(q, axis=-1), COC)
        next_modes = np.where(in_range, NEXT_MODE[modes, codes], INITIAL_MODE)
        return codes, next_modes

    def decide(self, states: np.ndarray, modes, tau_s=None, with_q: bool = True, kind_share=None):
        """Advisories of N single-intruder encounters: (codes (N,), next modes (N,), Q (N, 6)).

        An intruder beyond the modelled range (or a non-finite state), or for a 3-D policy
        beyond its vertical horizon, gets COC and resets the mode: no conflict now. with_q
        False: the policy is asked only about the intruders it answers (a closed-loop run
        spends most periods of an encounter out of range) and Q comes back None. kind_share
        (N,): each intruder's belief that it flies straight (see q_values)."""
        states = np.asarray(states, dtype=np.float64).reshape(-1, STATE_DIM)
        modes = np.broadcast_to(np.asarray(modes, dtype=np.int64), states.shape[:1])
        inside = self.threat(states, tau_s)
        if with_q:
            q = self.q_values(states, modes, tau_s, kind_share)
            codes, next_modes = self._choose(q, modes, inside)
            return codes, next_modes, q
        codes = np.full(len(states), COC, dtype=np.int64)
        next_modes = np.full(len(states), INITIAL_MODE, dtype=np.int64)
        rows = np.flatnonzero(inside)
        if len(rows):
            tau = None if tau_s is None else np.broadcast_to(np.asarray(tau_s, dtype=np.float64), inside.shape)[rows]
            share = None if kind_share is None else np.asarray(kind_share)[rows]
            q = self.q_values(states[rows], modes[rows], tau, share)
            codes[rows], next_modes[rows] = self._choose(q, modes[rows], np.ones(len(rows), dtype=bool))
        return codes, next_modes, None

    def decide_fused(self, states: np.ndarray, mode: int, fusion: str | None = None, tau_s=None, kind_share=None):
        """One advisory against several intruders (K, 5) in mode `mode`, with their tau (K,)
        for a 3-D policy (None: all co-altitude), and for a policy with a kind_belief each
        intruder's belief that it flies straight (kind_share (K,), None: the prior).

        The policy values of the intruders it answers (`threat`) are fused (per output, then
        arranged per advisory), the coherence rewards and the online costs added once.
        Returns (code, next_mode, fused Q (6,) or None when no intruder is a threat)."""
        states = np.asarray(states, dtype=np.float64).reshape(-1, STATE_DIM)
        if len(states) <= FUSED_ROWS_UP_TO:
            if tau_s is not None:
                tau_s = np.broadcast_to(np.asarray(tau_s, dtype=np.float64), states.shape[:1]).tolist()
            return self.decide_fused_rows(states.tolist(), mode, fusion, tau_s,
                                          None if kind_share is None else np.asarray(kind_share).tolist())
        inside, band = self._threat(states, tau_s)
        mode = int(mode)
        if not inside.any():
            return COC, INITIAL_MODE, None
        if not inside.all():
            states, band = states[inside], None if band is None else band[inside]
            if tau_s is not None:
                tau_s = np.broadcast_to(np.asarray(tau_s, dtype=np.float64), inside.shape)[inside]
            if kind_share is not None:
                kind_share = np.asarray(kind_share, dtype=np.float64)[inside]
        values = np.asarray(self._values(states, tau_s, band, kind_share),
                            dtype=np.float64).reshape(-1, self.space.n_outputs)
        online = self._fused_online(mode, band is None or bool((band == self._reversal_band).all()))
        q = fuse(values[:, self.space.column[mode]], fusion or self.fusion) + self.space.rewards[mode] + online
        code = int(np.argmax(q))  # as _choose: the first best advisory
        return code, int(NEXT_MODE[mode, code]), q

    def decide_fused_rows(self, rows: list, mode: int, fusion: str | None = None, tau_s: list | None = None,
                          kind_shares: list | None = None):
        """`decide_fused` of a few intruders given as Python rows [range, theta, psi, v_own,
        v_int] and their tau (a list, None: co-altitude): the gate (`_threat`), the bands and
        the clips of `_values` per row, then one policy call per band; the same values and
        decision as the array path (tests/core/test_advisor.py holds them equal). An advisory
        cycle's few rows cost more in numpy calls than in arithmetic, above all after the
        node's idle period. The rows are not changed. kind_shares: each row's belief that its
        intruder flies straight (a policy with a kind_belief; None: the prior)."""
        mode = int(mode)
        taus = tau_s
        lo, hi = self.accepted_intruder_speed_mps
        own_lo, own_hi = self.own_speed_mps
        int_lo, int_hi = self.intruder_speed_mps
        tau_max = self.model_config.tau_max_s if self.vertical and taus is not None else None
        banded = self._band_of is not None
        by_band: dict[int, list[int]] = {}
        clipped: dict[int, list[float]] = {}
        for k, row in enumerate(rows):
            v_int = row[V_INT]
            b = self._band_index_one(v_int) if banded else 0
            if not (row[RANGE] <= self._row_bands[b][1] and lo <= v_int <= hi):
                continue
            if tau_max is not None and not (taus[k] <= tau_max or taus[k] != taus[k]):  # NaN: co-altitude
                continue
            v_int = min(max(v_int, int_lo), int_hi)
            v_own = min(max(row[V_OWN], own_lo), own_hi)
            if banded:
                b_lo, b_hi = self._row_bands[b][2]
                v_int = min(max(v_int, b_lo), b_hi)
                b_lo, b_hi = self._row_bands[b][3]
                v_own = min(max(v_own, b_lo), b_hi)
            clipped[k] = [row[RANGE], row[THETA], row[PSI], v_own, v_int]
            by_band.setdefault(b, []).append(k)
        if not by_band:
            return COC, INITIAL_MODE, None
        n_outputs = self.space.n_outputs
        shares = kind_shares if self.kind_belief is not None else None
        if len(by_band) == 1:
            ((b, ks),) = by_band.items()
            values = self._row_values(b, [clipped[k] for k in ks], None if taus is None else [taus[k] for k in ks],
                                      None if shares is None else [shares[k] for k in ks])
        else:  # rows kept in their order: the fused sum adds them in it
            inside = sorted(k for ks in by_band.values() for k in ks)
            at = {k: i for i, k in enumerate(inside)}
            values = np.empty((len(inside), n_outputs))
            for b, ks in by_band.items():
                values[[at[k] for k in ks]] = self._row_values(
                    b, [clipped[k] for k in ks], None if taus is None else [taus[k] for k in ks],
                    None if shares is None else [shares[k] for k in ks])
        values = np.asarray(values, dtype=np.float64).reshape(-1, n_outputs)
        online = self._fused_online(mode, not banded or list(by_band) == [self._reversal_band])
        q = fuse(values[:, self.space.column[mode]], fusion or self.fusion) + self.space.rewards[mode] + online
        code = int(np.argmax(q))
        return code, int(NEXT_MODE[mode, code]), q

    def _row_values(self, band: int, rows: list[list[float]], taus: list[float] | None,
                    shares: list[float] | None = None) -> np.ndarray:
        """The values of band's policy for rows (gated and clipped), as `_values` asks them;
        shares: the rows' kind beliefs, for a band policy with a kind_belief."""
        policy = self._row_bands[band][0]
        vertical = self.vertical
        if shares is not None and getattr(policy, "kind_belief", None) is None:
            shares = None
        of_rows = getattr(policy, "values_of_rows", None)
        if of_rows is not None:
            return of_rows(rows, taus if vertical else None) if shares is None else \
                of_rows(rows, taus if vertical else None, shares)
        states = np.array(rows, dtype=np.float64)
        tau = None if taus is None or not vertical else np.array(taus, dtype=np.float64)
        if shares is not None:
            return policy.values(states, tau, kind_share=np.array(shares, dtype=np.float64))
        if not vertical:
            return policy.values(states)
        return policy.values(states, tau)
