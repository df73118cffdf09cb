"""Exact verification of score-table policies over boxes of states.

A table's value is multilinear inside each grid cell (and linear in tau between two stored
layers), so on any sub-box of one cell each output is a convex combination of its values at
the sub-box's corners, and so is every linear row D y + d of a violation case (the weights
sum to 1). A case is refuted on a sub-box when one of its rows is below -tolerance at every
corner; a sub-box is proven when every case is refuted there. The property's box is cut at
every grid node (so each piece lies in one cell and the corner values, read by the table's
own interpolation, are exact), the x-y extent of its range-bearing sector is covered by the
rectangle around it (conservative: more states than the box are checked), and a piece not
proven is halved across its widest side up to max_depth times. What is left is searched for
a counterexample on its corners, centre and random points through the real decision rule; none found, the answer is unknown
with the proven share of the pieces.

Sound (no false proof, up to the tolerance) and, with enough depth, complete: the corner
bound of a multilinear function tightens to its true range as the pieces shrink.
"""
from __future__ import annotations

import itertools
import time

import numpy as np
from acas_dqn_ros.core.actions import STATE_DIM
from acas_dqn_ros.core.table import ScoreTablePolicy, grid_points_to_states

from .verify import Case


class VerifiableTable:
    """A score-table policy with its decision rule, as the table verifier sees it."""

    def __init__(self, advisor):
        if not isinstance(advisor.policy, ScoreTablePolicy):
            raise ValueError(f"{advisor.name}: not a score table")
        self.advisor = advisor
        self.table = advisor.policy.table
        self.vertical = bool(self.table.model_config.vertical)

    @property
    def kind(self) -> str:
        return self.advisor.space.kind

    @property
    def input_dim(self) -> int:
        return STATE_DIM + 1 if self.vertical else STATE_DIM

    def q_map(self, mode: int) -> tuple[np.ndarray, np.ndarray]:
        matrix, offset = self.advisor.space.q_map(mode)
        return matrix, offset + self.advisor.margin_in(mode)

    def decide(self, raw_states: np.ndarray, mode: int):
        raw = np.asarray(raw_states).reshape(-1, self.input_dim)
        tau = raw[:, STATE_DIM] if self.vertical else None
        codes, _, q = self.advisor.decide(raw[:, :STATE_DIM], mode, tau)
        return codes, q

    def values_at(self, grid_points: np.ndarray, tau: np.ndarray | None) -> np.ndarray:
        """The table's outputs at grid coordinates (N, 5) [x, y, psi, v_own, v_int] and tau (N,)."""
        return self.table.lookup(grid_points_to_states(grid_points), tau)

    def node_cuts(self, lo: np.ndarray, hi: np.ndarray) -> list[np.ndarray]:
        """Per grid axis (x, y, psi, v_own, v_int and, 3-D, tau): lo, every node strictly inside
        (lo, hi), hi. Pieces between consecutive cuts lie in one cell."""
        axes = self.table.grid.axes()
        if self.vertical:
            axes = axes + [self.table.tau_layers_s]
        cuts = []
        for d, nodes in enumerate(axes):
            a, b = float(lo[d]), float(hi[d])
            inside = nodes[(nodes > a) & (nodes < b)]
            cuts.append(np.unique(np.concatenate([[a], inside, [b]])))
        return cuts


def sector_rectangle(r: tuple[float, float], theta: tuple[float, float]) -> tuple[tuple[float, float], tuple[float, float]]:
    """The x-y rectangle around {range in r, bearing in theta (rad, within [-pi, pi])}."""
    angles = [theta[0], theta[1]] + [a for a in (-np.pi, -np.pi / 2, 0.0, np.pi / 2, np.pi) if theta[0] < a < theta[1]]
    xs, ys = [], []
    for radius in r:
        for a in angles:
            xs.append(radius * np.cos(a))
            ys.append(radius * np.sin(a))
    return (min(xs), max(xs)), (min(ys), max(ys))


def _corner_offsets(dims: int) -> np.ndarray:
    return np.array(list(itertools.product((0, 1), repeat=dims)), dtype=np.int64)


def verify_table_box(policy: VerifiableTable, cases: list[Case], raw_lo: np.ndarray, raw_hi: np.ndarray,
                     is_violation, max_depth: int = 12, tolerance: float = 1e-5, deadline: float = np.inf,
                     chunk: int = 4096, samples_per_piece: int = 16, seed: int = 0) -> dict:
    """Verdict of the cases over one raw box (range, theta, psi, v_own, v_int[, tau])."""
    (x0, x1), (y0, y1) = sector_rectangle((raw_lo[0], raw_hi[0]), (raw_lo[1], raw_hi[1]))
    lo = np.array([x0, y0, raw_lo[2], raw_lo[3], raw_lo[4]] + ([raw_lo[5]] if policy.vertical else []))
    hi = np.array([x1, y1, raw_hi[2], raw_hi[3], raw_hi[4]] + ([raw_hi[5]] if policy.vertical else []))
    cuts = policy.node_cuts(lo, hi)
    dims = len(cuts)
    # pieces as (low, high) corners in grid coordinates; drop x-y pieces wholly outside the ring
    # a degenerate axis (tau 0..0: co-altitude) is one point: its piece has low = high
    lows = np.array(list(itertools.product(*[c[:-1] if len(c) > 1 else c for c in cuts])), dtype=np.float64)
    highs = np.array(list(itertools.product(*[c[1:] if len(c) > 1 else c for c in cuts])), dtype=np.float64)
    near = np.hypot(np.clip(0.0, lows[:, 0], highs[:, 0]), np.clip(0.0, lows[:, 1], highs[:, 1]))
    far = np.hypot(np.maximum(np.abs(lows[:, 0]), np.abs(highs[:, 0])), np.maximum(np.abs(lows[:, 1]), np.abs(highs[:, 1])))
    keep = (near <= raw_hi[0]) & (far >= raw_lo[0])
    lows, highs = lows[keep], highs[keep]
    rows = [(case.matrix, case.offset) for case in cases]
    scale = np.maximum(hi - lo, 1e-9)
    offsets = _corner_offsets(dims)
    n_pieces = len(lows)
    proven_weight, pieces_checked = 0.0, 0
    pending = [(lows, highs, 0)]
    unresolved_lo, unresolved_hi = [], []
    while pending:
        if time.monotonic() > deadline:
            return {"verdict": "unknown", "note": "time limit", "proven_fraction": proven_weight / max(n_pieces, 1),
                    "pieces": pieces_checked}
        plo, phi, depth = pending.pop()
        for start in range(0, len(plo), chunk):
            a, b = plo[start:start + chunk], phi[start:start + chunk]
            m = len(a)
            corners = a[:, None, :] + offsets[None, :, :] * (b - a)[:, None, :]  # (m, 2^D, D)
            flat = corners.reshape(-1, dims)
            y = policy.values_at(flat[:, :STATE_DIM], flat[:, STATE_DIM] if policy.vertical else None)
            y = y.reshape(m, len(offsets), -1)
            refuted_all = np.ones(m, dtype=bool)
            for matrix, offset in rows:
                g = np.einsum("rk,mck->mcr", matrix, y) + offset  # each row at each corner
                refuted_all &= (g.max(axis=1) < -tolerance).any(axis=1)
            proven_weight += float(refuted_all.sum()) / 2 ** depth
            pieces_checked += m
            open_lo, open_hi = a[~refuted_all], b[~refuted_all]
            if len(open_lo) == 0:
                continue
            found = _violation_in(policy, [(open_lo + open_hi) / 2.0], raw_lo, raw_hi, is_violation)
            if found is not None:
                return {"verdict": "counterexample", "state": found, "proven_fraction": None,
                        "pieces": pieces_checked, "note": ""}
            if depth >= max_depth:
                unresolved_lo.append(open_lo)
                unresolved_hi.append(open_hi)
                continue
            # halve each open piece across its widest side (in units of the whole box)
            axis = np.argmax((open_hi - open_lo) / scale, axis=1)
            mid = (open_lo[np.arange(len(axis)), axis] + open_hi[np.arange(len(axis)), axis]) / 2.0
            left_hi, right_lo = open_hi.copy(), open_lo.copy()
            left_hi[np.arange(len(axis)), axis] = mid
            right_lo[np.arange(len(axis)), axis] = mid
            pending.append((np.concatenate([open_lo, right_lo]), np.concatenate([left_hi, open_hi]), depth + 1))
    if not unresolved_lo:
        return {"verdict": "proven", "note": "", "proven_fraction": 1.0, "pieces": pieces_checked}
    ulo, uhi = np.concatenate(unresolved_lo), np.concatenate(unresolved_hi)
    rng = np.random.default_rng(seed)
    draws = [ulo, uhi] + [ulo + rng.random(ulo.shape) * (uhi - ulo) for _ in range(samples_per_piece)]
    found = _violation_in(policy, draws, raw_lo, raw_hi, is_violation)
    if found is not None:
        return {"verdict": "counterexample", "state": found, "proven_fraction": None, "pieces": pieces_checked,
                "note": ""}
    return {"verdict": "unknown", "note": f"{len(ulo)} pieces neither proven nor violated at depth {max_depth}",
            "proven_fraction": proven_weight / max(n_pieces, 1), "pieces": pieces_checked}


def _violation_in(policy: VerifiableTable, draws, raw_lo, raw_hi, is_violation):
    """The first of some grid-coordinate points that lies in the raw box and breaks the claim."""
    for pts in draws:
        states = grid_points_to_states(pts[:, :STATE_DIM])
        raw = np.concatenate([states, pts[:, STATE_DIM:]], axis=1) if policy.vertical else states
        inside = _inside_box(raw, raw_lo, raw_hi)
        if inside.any():
            bad = np.flatnonzero(inside)[is_violation(raw[inside])]
            if len(bad):
                return raw[bad[0]]
    return None


def _inside_box(raw: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    return np.all((raw >= lo - 1e-9) & (raw <= hi + 1e-9), axis=1)
