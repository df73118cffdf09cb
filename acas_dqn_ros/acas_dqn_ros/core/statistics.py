"""The evaluator's statistics: alert counts per encounter (also the encounter monitor's),
a rollout's summary, the geometry classes and the paired NMAC test."""
from __future__ import annotations

import math

import numpy as np

from .actions import IS_ALERT, NUM_ACTIONS, TURN_SENSE
from .model import EncounterModel, wrap_angle
from .rollouts import Rollout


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


def loss_of_separation(rollout: Rollout, model: EncounterModel) -> np.ndarray:
    """Per encounter: did the aircraft come within r_min_m horizontally while within
    los_vertical_m vertically (co-altitude rollouts: within r_min_m)."""
    sep = rollout.min_separation_m if rollout.min_separation_los_m is None else rollout.min_separation_los_m
    return sep < model.config.r_min_m


def summarize(rollout: Rollout, model: EncounterModel) -> dict[str, float]:
    stats = alert_statistics(rollout.actions)
    sep = rollout.min_separation_m
    horizontal = sep if rollout.min_horizontal_m is None else rollout.min_horizontal_m
    return {
        "encounters": int(len(sep)),
        "p_nmac": float(np.mean(sep < model.config.nmac_m)),
        "p_los": float(np.mean(loss_of_separation(rollout, model))),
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


def by_geometry(rollout: Rollout, initial_states: np.ndarray, nmac_m: float) -> dict[str, dict]:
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


def risk_ratio(value: float, reference: float) -> float | None:
    """value / reference (None when the reference is 0)."""
    return None if reference == 0 else value / reference


