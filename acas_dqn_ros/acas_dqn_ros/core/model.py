"""The encounter model of section II: reward, stochastic 5-second dynamics, normalization.

Everything is vectorized over leading axes with numpy. The transition is split into a
deterministic function of standard-normal noise (`transition`) and samplers that draw
that noise, so the evaluator can replay identical noise for every policy it compares.
"""
from __future__ import annotations

import math

import numpy as np

from .actions import BANK_MEAN_DEG, IS_ALERT, PSI, RANGE, STATE_DIM, THETA, V_INT, V_OWN
from .config import EncounterModelConfig


MIN_TURN_SPEED_MPS = 1.0
"""Turn rates are computed at no less than this speed: a hovering aircraft's heading does not
move it, and the coordinated-turn rate g tan(bank) / v has no limit at 0."""


def wrap_angle(angle_rad: np.ndarray) -> np.ndarray:
    """Wrap angles into [-pi, pi)."""
    return (np.asarray(angle_rad) + np.pi) % (2.0 * np.pi) - np.pi


def wrap_angle_one(angle_rad: float) -> float:
    """`wrap_angle` of one Python float, bit for bit (float % is the C library's fmod, as numpy's)."""
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi


def segment_min_distance(x0, y0, dx, dy) -> np.ndarray:
    """Smallest distance from the origin to the segment (x0, y0) -> (x0 + dx, y0 + dy)."""
    length2 = dx * dx + dy * dy
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(length2 > 0.0, -(x0 * dx + y0 * dy) / np.where(length2 > 0.0, length2, 1.0), 0.0)
    t = np.clip(t, 0.0, 1.0)
    return np.hypot(x0 + t * dx, y0 + t * dy)


class EncounterModel:
    """The MDP: `state = [range_m, theta_rad, psi_rad, v_own_mps, v_int_mps]`."""

    def __init__(self, config: EncounterModelConfig | None = None):
        self.config = config or EncounterModelConfig()
        c = self.config
        lo = np.array([0.0, -np.pi, -np.pi, c.own_speed_min_mps, c.intruder_speed_min_mps])
        hi = np.array([c.range_max_m, np.pi, np.pi, c.own_speed_max_mps, c.intruder_speed_max_mps])
        self.state_low = lo
        self.state_high = hi
        # Section III: inputs normalized to mean 0 and range 1.
        self.state_mean = (lo + hi) / 2.0
        self.state_range = hi - lo
        # a 3-D policy's inputs: the five states, then tau over [0, tau_max_s]
        self.input_mean = np.append(self.state_mean, c.tau_max_s / 2.0) if c.vertical else self.state_mean
        self.input_range = np.append(self.state_range, c.tau_max_s) if c.vertical else self.state_range

    @property
    def input_dim(self) -> int:
        return len(self.input_mean)

    # ----------------------------------------------------------------- reward
    def separation_reward(self, r_sep_m: np.ndarray) -> np.ndarray:
        """R1 = -w / (1 + exp((r_sep - r_min) / C)), plus the pointed NMAC penalty when its
        scale is not 0."""
        c = self.config
        r_sep_m = np.asarray(r_sep_m, dtype=np.float64)
        z = np.clip((r_sep_m - c.r_min_m) / c.smoothing_c_m, -500.0, 500.0)
        r1 = -c.separation_weight / (1.0 + np.exp(z))
        if c.nmac_penalty > 0.0:
            z_nmac = np.clip((r_sep_m - c.nmac_m) / c.nmac_smoothing_m, -500.0, 500.0)
            r1 = r1 - c.nmac_penalty / (1.0 + np.exp(z_nmac))
        return r1

    def action_reward(self, actions: np.ndarray) -> np.ndarray:
        """R2 + R3: bank penalty on the advised bank and the alert penalty."""
        c = self.config
        actions = np.asarray(actions)
        bank = BANK_MEAN_DEG[actions]
        return -c.bank_penalty_per_deg2 * bank * bank - c.alert_penalty * IS_ALERT[actions]

    def reward(self, r_sep_m: np.ndarray, actions: np.ndarray) -> np.ndarray:
        return self.separation_reward(r_sep_m) + self.action_reward(actions)

    # --------------------------------------------------------------- dynamics
    def true_bank_deg(self, actions: np.ndarray, z_bank: np.ndarray) -> np.ndarray:
        """Pilot model: N(advised, bank_noise) under an advisory, N(0, coc_noise) under COC."""
        c = self.config
        actions = np.asarray(actions)
        sigma = np.where(IS_ALERT[actions], c.bank_noise_deg, c.coc_bank_noise_deg)
        return BANK_MEAN_DEG[actions] + sigma * z_bank

    def heading_change_rad(self, bank_deg: np.ndarray, speed_mps: np.ndarray) -> np.ndarray:
        """Ownship heading change over one period at a held bank (left turn positive).

        In the paper's model the aircraft flies straight through the period and the turn
        is applied at its end (equations 3-8); the ownship node moves the same way.
        """
        c = self.config
        return c.gravity_mps2 * np.tan(np.deg2rad(bank_deg)) / np.maximum(speed_mps, MIN_TURN_SPEED_MPS) * c.dt_s

    def intruder_turn_rad(self, intruder_bank_deg, speed_mps) -> np.ndarray:
        """The intruder's heading change over one period at its true bank (left positive):
        the same coordinated turn, applied at the period's end, as the ownship's."""
        return self.heading_change_rad(intruder_bank_deg, speed_mps)

    def intruder_bank_components(self) -> tuple[np.ndarray, np.ndarray]:
        """The intruder's bank in one period as the relative MDP sees it: a mixture of normals
        N(mean_k, intruder_bank_noise_deg) with weights w_k. The MDP does not hold whether the
        intruder is in a deliberate turn, so it sees the manoeuvre model's long-run share of
        turning periods, split over both senses (the evaluator flies the turns with memory)."""
        c = self.config
        share = c.intruder_turn_model.turn_share
        if share <= 0.0:
            return np.zeros(1), np.ones(1)
        b = c.intruder_turn_bank_deg
        return np.array([0.0, -b, b]), np.array([1.0 - share, share / 2.0, share / 2.0])

    def intruder_bank_quadrature(self, n_points: int) -> tuple[np.ndarray, np.ndarray]:
        """Nodes (deg) and weights (sum 1) of the intruder's bank for an expectation: n_points
        Gauss-Hermite points per mixture component (one point at 0 for the straight intruder)."""
        means, weights = self.intruder_bank_components()
        sd = self.config.intruder_bank_noise_deg
        if sd <= 0.0 or n_points <= 1:
            return means, weights
        z, w = np.polynomial.hermite_e.hermegauss(n_points)
        w = w / w.sum()
        return (means[:, None] + sd * z[None, :]).ravel(), (weights[:, None] * w[None, :]).ravel()

    def sample_intruder_bank(self, rng: np.random.Generator, shape) -> np.ndarray:
        """Draws of the intruder's bank (deg) from the MDP's view of it (see
        intruder_bank_components); all zeros for the paper's straight intruder."""
        means, weights = self.intruder_bank_components()
        sd = self.config.intruder_bank_noise_deg
        if len(means) == 1 and sd <= 0.0:
            return np.zeros(shape)
        bank = means[rng.choice(len(means), size=shape, p=weights)] if len(means) > 1 else np.zeros(shape)
        return bank + sd * rng.standard_normal(shape) if sd > 0.0 else bank

    def clip_own_speed(self, speed_mps: np.ndarray) -> np.ndarray:
        return np.clip(speed_mps, self.config.own_speed_min_mps, self.config.own_speed_max_mps)

    def clip_intruder_speed(self, speed_mps: np.ndarray) -> np.ndarray:
        return np.clip(speed_mps, self.config.intruder_speed_min_mps, self.config.intruder_speed_max_mps)

    def next_speed(self, speed_mps: np.ndarray, z: np.ndarray, who: str) -> np.ndarray:
        """The policy's model's speed after one period for standard-normal draws z (who: ownship
        or intruder): the walk clipped to the envelope, its noise tapered near the edges when
        speed_noise_edge_sds > 0 (EncounterModelConfig)."""
        c = self.config
        lo, hi = c.speed_range_mps(who)
        sd = c.speed_noise_mps
        if c.speed_noise_edge_sds > 0.0:
            sd = np.minimum(sd, np.maximum(np.minimum(speed_mps - lo, hi - speed_mps), 0.0) / c.speed_noise_edge_sds)
        return np.clip(speed_mps + sd * z, lo, hi)

    def relative_segment(self, states: np.ndarray):
        """The intruder's straight relative path over one period: start (x0, y0) and step
        (dx, dy), ownship frame (x ahead, y left, m), equations (3)-(4)."""
        states = np.asarray(states, dtype=np.float64)
        r, theta, psi = states[..., RANGE], states[..., THETA], states[..., PSI]
        v_own, v_int = states[..., V_OWN], states[..., V_INT]
        dt = self.config.dt_s
        return r * np.cos(theta), r * np.sin(theta), (v_int * np.cos(psi) - v_own) * dt, v_int * np.sin(psi) * dt

    def transition(self, states: np.ndarray, actions: np.ndarray, z_bank: np.ndarray,
                   z_v_own: np.ndarray, z_v_int: np.ndarray, intruder_bank_deg=0.0):
        """Advance states one advisory period with given standard-normal noise.

        `states` has shape (..., 5); `actions`, the noise arrays and the intruder's true
        bank this period (deg, left positive; 0 for the paper's straight intruder) broadcast
        against `states[..., 0]`. Returns (next_states, rewards, r_sep_m, terminal), where
        r_sep_m is the smallest separation during the period and terminal marks an intruder
        past range_max_m. Equations (3)-(8) of the paper, with atan2 for the bearing; the
        intruder's turn, like the ownship's, acts at the period's end, so it rotates psi and
        leaves the bearing alone (the tracks bend at the period boundaries).
        """
        c = self.config
        states = np.asarray(states, dtype=np.float64)
        r, theta, psi = states[..., RANGE], states[..., THETA], states[..., PSI]
        v_own, v_int = states[..., V_OWN], states[..., V_INT]
        shape = np.broadcast_shapes(r.shape, np.shape(actions), np.shape(z_bank), np.shape(intruder_bank_deg))
        x0 = r * np.cos(theta)
        y0 = r * np.sin(theta)
        dx = (v_int * np.cos(psi) - v_own) * c.dt_s  # (3)
        dy = v_int * np.sin(psi) * c.dt_s  # (4)
        x1 = x0 + dx
        y1 = y0 + dy
        r_sep = segment_min_distance(x0, y0, dx, dy)
        dpsi = -self.heading_change_rad(self.true_bank_deg(actions, z_bank), v_own)  # (5)
        nxt = np.empty(shape + (STATE_DIM,), dtype=np.float64)
        nxt[..., RANGE] = np.hypot(x1, y1)  # (6)
        nxt[..., THETA] = wrap_angle(np.arctan2(y1, x1) + dpsi)  # (7)
        dpsi_int = self.intruder_turn_rad(intruder_bank_deg, v_int) if np.any(intruder_bank_deg) else 0.0
        nxt[..., PSI] = wrap_angle(psi + dpsi + dpsi_int)  # (8), and the intruder's own turn
        nxt[..., V_OWN] = self.next_speed(v_own, z_v_own, "ownship")
        nxt[..., V_INT] = self.next_speed(v_int, z_v_int, "intruder")
        r_sep = np.broadcast_to(r_sep, shape)
        rewards = self.reward(r_sep, np.broadcast_to(actions, shape))
        terminal = nxt[..., RANGE] > c.range_max_m
        return nxt, rewards, r_sep, terminal

    def sample_successors(self, states: np.ndarray, actions: np.ndarray, n_successors: int,
                          rng: np.random.Generator):
        """G.nextStates: K sampled successors of each state.

        states (N, 5), actions (N,) -> next_states (N, K, 5), rewards (N, K),
        terminal (N, K).
        """
        nxt, rewards, _, terminal = self._sampled_transition(states, actions, n_successors, rng)
        return nxt, rewards, terminal

    def _sampled_transition(self, states: np.ndarray, actions: np.ndarray, n_successors: int,
                            rng: np.random.Generator):
        """The noise draws of K successors of each state (the pilot's bank and both speeds,
        then the intruder's bank when it turns: one order, so every sampler sees the same
        stream) and the transition: (next (N, K, 5), rewards, r_sep, terminal)."""
        states = np.asarray(states, dtype=np.float64)
        n = states.shape[0]
        z = rng.standard_normal((3, n, n_successors))
        intruder_bank = self.sample_intruder_bank(rng, (n, n_successors)) if self.config.intruder_turns else 0.0
        return self.transition(states[:, None, :], np.asarray(actions)[:, None], z[0], z[1], z[2], intruder_bank)

    def random_inputs(self, n: int, rng: np.random.Generator, tau_zero_fraction: float = 0.3) -> np.ndarray:
        """Policy inputs drawn for training: the states of random_states, and for the 3-D model
        tau in a sixth column (tau_zero_fraction of them at 0, co-altitude; the rest uniform
        over [0, tau_max_s])."""
        states = self.random_states(n, rng)
        if not self.config.vertical:
            return states
        tau = rng.uniform(0.0, self.config.tau_max_s, n)
        tau[rng.random(n) < tau_zero_fraction] = 0.0
        return np.concatenate([states, tau[:, None]], axis=1)

    def sample_input_successors(self, inputs: np.ndarray, actions: np.ndarray, n_successors: int,
                                rng: np.random.Generator):
        """sample_successors over policy inputs. For the 3-D model tau falls by dt each period
        (0 once vertically close) and the separation penalty applies to the share of the
        period spent vertically close, max(0, 1 - tau / dt): the Q-learning counterpart of the
        table's tau layers (layer 0 penalized, the layers above not, read linearly in tau)."""
        if not self.config.vertical:
            return self.sample_successors(inputs, actions, n_successors, rng)
        inputs = np.asarray(inputs, dtype=np.float64)
        states, tau = inputs[:, :STATE_DIM], inputs[:, STATE_DIM]
        nxt, _, r_sep, terminal = self._sampled_transition(states, actions, n_successors, rng)
        actions = np.asarray(actions)[:, None]
        close_share = np.clip(1.0 - tau / self.config.dt_s, 0.0, 1.0)[:, None]
        rewards = close_share * self.separation_reward(r_sep) + self.action_reward(np.broadcast_to(actions, r_sep.shape))
        tau_next = np.broadcast_to(np.maximum(tau - self.config.dt_s, 0.0)[:, None, None], nxt.shape[:2] + (1,))
        return np.concatenate([nxt, tau_next], axis=2), rewards, terminal

    def random_states(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """G.randomState: states drawn uniformly over the state box."""
        return rng.uniform(self.state_low, self.state_high, size=(n, STATE_DIM))

    # ---------------------------------------------------------- normalization
    def normalize(self, states: np.ndarray) -> np.ndarray:
        return (np.asarray(states) - self.state_mean) / self.state_range


def relative_state(own_xy_m, own_heading_rad, own_speed_mps, int_xy_m, int_heading_rad, int_speed_mps):
    """World-frame positions (ENU, metres) and headings (REP 103, rad) to the MDP state.

    Broadcasts over leading axes; the last axis of the xy arguments is (east, north).
    """
    own_xy_m = np.asarray(own_xy_m, dtype=np.float64)
    int_xy_m = np.asarray(int_xy_m, dtype=np.float64)
    d = int_xy_m - own_xy_m
    own_heading_rad = np.asarray(own_heading_rad, dtype=np.float64)
    rng_m = np.hypot(d[..., 0], d[..., 1])
    theta = wrap_angle(np.arctan2(d[..., 1], d[..., 0]) - own_heading_rad)
    psi = wrap_angle(np.asarray(int_heading_rad) - own_heading_rad)
    return np.stack(np.broadcast_arrays(rng_m, theta, psi, np.asarray(own_speed_mps, dtype=np.float64),
                                        np.asarray(int_speed_mps, dtype=np.float64)), axis=-1)
