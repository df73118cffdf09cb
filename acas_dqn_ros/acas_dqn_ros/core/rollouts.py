"""Closed-loop rollouts of the evaluator, vectorized: an advisor flies a set of encounters in
the relative model (`simulate`), or both aircraft fly in the world frame when the intruder is
equipped (`simulate_world`); `fly` picks the one an intruder model needs."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .actions import COC, RANGE, STATE_DIM, V_INT
from .advisor import INITIAL_MODE, Advisor
from .encounter_sets import EncounterSet
from .intruders import IntruderModel
from .model import EncounterModel, relative_state, segment_min_distance, wrap_angle
from .vertical import window_min_distance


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
             vertical: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
             initial_kind_share: np.ndarray | None = None) -> Rollout:
    """Fly every encounter closed loop from COC: advise (the advisor's rule, its mode
    carried from period to period), step the model with the given noise and the intruder's
    true bank in each period ((N, T), deg; None: straight). vertical: (h (N, T + 1), vz_own
    (N, T), vz_int (N, T)) from EncounterSet.vertical_profile (None: co-altitude, level); an
    altitude-aware advisor reads tau from them, and the separations are the cylinders'. An
    advisor whose policy has a belief over the intruder's kind carries it per encounter from
    initial_kind_share (N,) (None: its prior), updated each period from the intruder's turn."""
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
        belief = None
        if advisor.kind_belief is not None:
            belief = (advisor.kind_belief.initial(hi - lo) if initial_kind_share is None
                      else np.array(initial_kind_share[lo:hi], dtype=np.float64))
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
            a, modes, _ = advisor.decide(states, modes, tau, with_q=False, kind_share=belief)
            intruder_bank = 0.0 if intruder_bank_deg is None else intruder_bank_deg[lo:hi, t]
            if belief is not None:  # the intruder's track shows its heading change of this period
                v_int = states[:, V_INT]
                belief = advisor.kind_belief.update(belief, model.intruder_turn_rad(intruder_bank, v_int), v_int)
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
                   vertical: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
                   initial_kind_share: np.ndarray | None = None) -> PairRollout:
    """Both aircraft in the world frame (ENU; the ownship starts at the origin heading east):
    every period each aircraft that is equipped decides from its own relative state and its
    own mode, flies straight for dt and turns at the period's end by its true bank (the
    pilot model around its advisory, its noise: the ownship's noise[0], the intruder's
    intruder_normals), and both speeds take their step. Unequipped, the intruder banks
    intruder_bank_deg (None: straight). Agrees with `simulate` when the intruder is
    unequipped (tests/core/test_evaluate.py checks it). vertical as in `simulate`; the
    intruder's own view of it is h negated, the rates swapped. An advisor with a belief over
    the other aircraft's kind carries it as `simulate` does (and as the node does per track):
    the ownship's from initial_kind_share (None: its prior), updated each period from the
    intruder's heading change; an equipped intruder's from its prior, from the ownship's."""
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
    belief = int_belief = None
    if advisor.kind_belief is not None:
        belief = (advisor.kind_belief.initial(n) if initial_kind_share is None
                  else np.array(initial_kind_share, dtype=np.float64))
    if intruder_advisor is not None and intruder_advisor.kind_belief is not None:
        int_belief = intruder_advisor.kind_belief.initial(n)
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
        a, modes, _ = advisor.decide(states, modes, tau, with_q=False, kind_share=belief)
        if intruder_advisor is not None:
            a_int, int_modes, _ = intruder_advisor.decide(intruder_view(states), int_modes, tau_int, with_q=False,
                                                          kind_share=int_belief)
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
        own_turn = model.heading_change_rad(model.true_bank_deg(a, noise[0, :, t]), own_speed)
        int_turn = model.intruder_turn_rad(int_bank, int_speed)
        if belief is not None:  # each track shows its heading change of this period
            belief = advisor.kind_belief.update(belief, int_turn, int_speed)
        if int_belief is not None:
            int_belief = intruder_advisor.kind_belief.update(int_belief, own_turn, own_speed)
        own_heading = wrap_angle(own_heading + own_turn)
        int_heading = wrap_angle(int_heading + int_turn)
        own_speed = model.clip_own_speed(own_speed + c.speed_noise_mps * noise[1, :, t])
        int_speed = model.clip_intruder_speed(int_speed + c.speed_noise_mps * noise[2, :, t])
    return PairRollout(sep, actions, total_reward, history, mode_history, los if vertical is not None else sep,
                       horizontal, int_actions, own_xy, int_xy)


def fly(advisor: Advisor, model: EncounterModel, encounters: EncounterSet, intruder: IntruderModel,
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
    share = None
    if advisor.kind_belief is not None and encounters.config.track_history_periods > 0:
        v_int = encounters.initial_states[:, V_INT]
        share = advisor.kind_belief.after_periods(model.intruder_turn_rad(encounters.history_banks(intruder),
                                                                          v_int[:, None]), v_int)
    return simulate(advisor, model, encounters.initial_states, encounters.noise, intruder_bank_deg=banks,
                    vertical=vertical, initial_kind_share=share)


