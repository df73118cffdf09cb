"""The vertical side of an encounter: tau, the cylinder separations, vertical manoeuvres.

The advisories stay horizontal (the paper's banks). As in ACAS Xu's horizontal logic, the
vertical situation enters the policy as tau, the time until the vertical separation falls
under the model's vertical threshold at the present vertical rates (0 when it already has,
infinite when it never will); an intruder whose tau exceeds the policy's vertical horizon is
no threat. Why tau and not h and both rates as inputs: the table stays a stack of the 2-D
tables (one per tau, each a single Bellman backup of the one before), the network gains one
input, and a vertically separated intruder is answered exactly (no threat) instead of
approximately by a network that must learn a flat region over three more inputs.

ROS-free, numpy only.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

VERTICAL_INPUT_NAMES: tuple[str, ...] = ("h_m", "vz_own_mps", "vz_int_mps")
"""The raw vertical inputs of a 3-D policy's exported graph (ONNX), after the five horizontal
ones: intruder altitude minus ownship altitude (m, up), ownship and intruder vertical speed
(m/s, up positive)."""
TAU_INPUT_NAME = "tau_s"


def vertical_tau_s(h_m, vz_own_mps, vz_int_mps, threshold_m: float) -> np.ndarray:
    """Time (s) until |h| falls under threshold_m at constant vertical rates: 0 when it is
    already under, inf when the aircraft do not converge vertically. Non-finite inputs (an
    altitude nobody knows) give 0: such an intruder is treated as co-altitude."""
    h = np.asarray(h_m, dtype=np.float64)
    closing = -np.sign(h) * (np.asarray(vz_int_mps, dtype=np.float64) - np.asarray(vz_own_mps, dtype=np.float64))
    gap = np.abs(h) - threshold_m
    with np.errstate(divide="ignore", invalid="ignore"):
        tau = np.where(gap <= 0.0, 0.0, np.where(closing > 0.0, gap / np.where(closing > 0.0, closing, 1.0), np.inf))
    return np.where(np.isfinite(h) & np.isfinite(closing), tau, 0.0)


def vertical_tau_one_s(h_m: float, vz_own_mps: float, vz_int_mps: float, threshold_m: float) -> float:
    """`vertical_tau_s` of one intruder in scalar Python, bit for bit (the advisory cycle's
    few tracks, where numpy's per-call cost exceeds the arithmetic)."""
    rate_m = vz_int_mps - vz_own_mps
    if not (math.isfinite(h_m) and math.isfinite(rate_m)):
        return 0.0
    gap = abs(h_m) - threshold_m
    if gap <= 0.0:
        return 0.0
    closing = -rate_m if h_m > 0.0 else rate_m  # -sign(h) * rate, h nonzero here
    return gap / closing if closing > 0.0 else math.inf


def vertical_tau_interval_s(h_m: tuple[float, float], vz_own_mps: tuple[float, float],
                            vz_int_mps: tuple[float, float], threshold_m: float) -> tuple[float, float]:
    """[lowest, highest] of `vertical_tau_s` over a box of relative altitudes and both rates
    (each a (low, high) pair): the interval a verifier must cover. tau = (|h| - threshold) /
    closing speed, so over a box on one side of the vertical band its extremes are the
    nearest gap over the fastest closing and the farthest gap over the slowest (inf when
    some point of the box does not close); a box reaching into the band has lowest 0."""
    h_lo, h_hi = h_m
    vo_lo, vo_hi = vz_own_mps
    vi_lo, vi_hi = vz_int_mps
    if h_lo <= threshold_m and h_hi >= -threshold_m:  # the box reaches the vertical band
        return 0.0, (0.0 if -threshold_m <= h_lo and h_hi <= threshold_m else float("inf"))
    above = h_lo > 0.0
    gap_lo = (h_lo if above else -h_hi) - threshold_m
    gap_hi = (h_hi if above else -h_lo) - threshold_m
    # closing speed -sign(h) (vz_int - vz_own): its range over the box
    close_hi = (vo_hi - vi_lo) if above else (vi_hi - vo_lo)
    close_lo = (vo_lo - vi_hi) if above else (vi_lo - vo_hi)
    lowest = float("inf") if close_hi <= 0.0 else gap_lo / close_hi
    highest = float("inf") if close_lo <= 0.0 else gap_hi / close_lo
    return float(lowest), float(highest)


def window_min_distance(x0, y0, dx, dy, h0, dh, limit_m: float) -> np.ndarray:
    """Smallest horizontal distance over the straight segment (x0, y0) -> (x0 + dx, y0 + dy)
    while the vertical separation h0 + dh s (s in [0, 1]) is under limit_m: the closest
    approach inside a cylinder of half-height limit_m. inf where the segment never is."""
    x0, y0, dx, dy, h0, dh = np.broadcast_arrays(*(np.asarray(a, dtype=np.float64) for a in (x0, y0, dx, dy, h0, dh)))
    with np.errstate(divide="ignore", invalid="ignore"):
        moving = np.abs(dh) > 1e-12
        s_a = np.where(moving, (-limit_m - h0) / np.where(moving, dh, 1.0), -np.inf)
        s_b = np.where(moving, (limit_m - h0) / np.where(moving, dh, 1.0), np.inf)
    lo = np.where(moving, np.minimum(s_a, s_b), np.where(np.abs(h0) < limit_m, 0.0, np.inf))
    hi = np.where(moving, np.maximum(s_a, s_b), np.where(np.abs(h0) < limit_m, 1.0, -np.inf))
    lo, hi = np.maximum(lo, 0.0), np.minimum(hi, 1.0)
    length2 = dx * dx + dy * dy
    with np.errstate(invalid="ignore", divide="ignore"):
        s_star = np.where(length2 > 0.0, -(x0 * dx + y0 * dy) / np.where(length2 > 0.0, length2, 1.0), 0.0)
    s = np.clip(s_star, lo, np.maximum(hi, lo))
    dist = np.hypot(x0 + s * dx, y0 + s * dy)
    return np.where(hi >= lo, dist, np.inf)


def policy_tau_s(tau_s, tau_max_s: float) -> np.ndarray:
    """tau as a 3-D policy reads it: clipped to [0, tau_max_s] (callers drop intruders beyond)."""
    # fmax takes 0 for NaN (and -inf); +inf clips to tau_max_s
    return np.minimum(np.fmax(np.asarray(tau_s, dtype=np.float64), 0.0), tau_max_s)


def policy_tau_one_s(tau_s: float | None, tau_max_s: float) -> float:
    """`policy_tau_s` of one tau (None: co-altitude, 0), bit for bit."""
    if tau_s is None or tau_s != tau_s:  # NaN reads 0, as fmax gives
        return 0.0
    tau_s = max(tau_s, 0.0)  # -0.0 stays -0.0, as in fmax
    return tau_s if tau_s < tau_max_s else float(tau_max_s)


VERTICAL_KINDS = ("level", "random")


@dataclass(frozen=True)
class VerticalManoeuvres:
    """How an aircraft changes its vertical rate in a world simulation, period by period: its
    rate in a period is its planned rate plus noise; with probability change_prob per period a
    level aircraft starts a climb or a descent at rate_mps (either sense), held a geometric
    number of periods of mean periods, and a climbing or descending one levels off."""

    rate_noise_mps: float = 0.0
    """sd of the vertical rate around the planned one, drawn afresh each period (m/s)."""
    change_prob: float = 0.0
    """Probability per period of a vertical manoeuvre: start a climb or descent when level,
    level off when climbing or descending."""
    rate_mps: float = 2.0
    """Rate of a started climb or descent (m/s)."""
    periods: float = 3.0
    """Mean length of a started climb or descent (periods, geometric, at least 1)."""

    def __post_init__(self) -> None:
        if self.rate_noise_mps < 0 or not 0 <= self.change_prob <= 1 or self.periods < 1 or self.rate_mps < 0:
            raise ValueError(f"invalid vertical manoeuvres {self}")

    @property
    def manoeuvres(self) -> bool:
        return self.change_prob > 0.0

    def step_rate(self, planned: np.ndarray, remaining: np.ndarray, uniforms: np.ndarray, normals: np.ndarray):
        """One period, vectorized: planned rates (N,) and started-manoeuvre periods remaining
        (N,), noise uniforms (3, N) (change, sense, length) and normals (N,) -> (rate flown this
        period, planned rate after it, remaining). The one rule the evaluator and the aircraft
        nodes follow."""
        planned = np.asarray(planned, dtype=np.float64)
        remaining = np.asarray(remaining, dtype=np.int64)
        if self.manoeuvres:
            change = uniforms[0] < self.change_prob
            level = np.abs(planned) < 1e-9
            start = change & level & (remaining == 0)
            level_off = change & ~level & (remaining == 0)
            sense = np.where(uniforms[1] < 0.5, -1.0, 1.0)
            p_continue = 1.0 - 1.0 / self.periods
            length = (1 + np.floor(np.log(np.maximum(uniforms[2], 1e-300)) / np.log(p_continue))
                      if p_continue > 0 else np.ones(planned.shape))
            planned = np.where(start, sense * self.rate_mps, np.where(level_off, 0.0, planned))
            remaining = np.where(start, np.minimum(length, 10_000).astype(np.int64), remaining)
            rate = planned + self.rate_noise_mps * np.asarray(normals, dtype=np.float64)
            after = np.maximum(remaining - 1, 0)
            planned = np.where((remaining > 0) & (after == 0), 0.0, planned)  # a started climb or descent ends
            return rate, planned, after
        return planned + self.rate_noise_mps * np.asarray(normals, dtype=np.float64), planned, remaining

    def rate_schedule(self, initial_rate: np.ndarray, uniforms: np.ndarray, normals: np.ndarray) -> np.ndarray:
        """Vertical rate (m/s) flown in every period, (N, T), from the initial planned rates
        (N,), uniforms (3, N, T) and normals (N, T)."""
        n, n_steps = normals.shape
        rates = np.empty((n, n_steps))
        planned = np.asarray(initial_rate, dtype=np.float64).copy()
        remaining = np.zeros(n, dtype=np.int64)
        for t in range(n_steps):
            rates[:, t], planned, remaining = self.step_rate(planned, remaining, uniforms[:, :, t], normals[:, t])
        return rates
