"""Exact verification of ReLU Q-networks over boxes of states: bound propagation, input
splitting and a mixed-integer encoding solved with HiGHS.

A *claim* on the advisory is checked through its negation, the violation: a disjunction of
*cases*, each a conjunction of linear inequalities on the network's outputs (`D y + d >= 0`
row by row). "The advisory is never RIGHT_20" is violated where RIGHT_20 wins the argmax,
i.e. where Q(RIGHT_20) - Q(b) >= 0 for every other b: one case. A box is **proven** when no
case is feasible anywhere in it, and a **counterexample** is a concrete state inside it that
satisfies one case and, run through the real network and decision rule, breaks the claim.

The method (sound and complete for ReLU networks, up to the LP tolerances of the solver):
1. Linear bounds on every pre-activation over the box (CROWN-style back-substitution,
   Zhang et al. 2018): a case is refuted on a box when one of its rows has an upper bound
   below -tolerance (so float32 rounding cannot undo the proof).
2. Otherwise, if the network is small enough on that box (few unstable ReLUs), the case is
   decided exactly as a MILP: each unstable ReLU y = max(0, z) with l < 0 < u becomes
   y >= 0, y >= z, y <= z - l (1 - s), y <= u s with s binary, big-M constants l, u from step 1.
3. Otherwise (or at a MILP time limit) the box is bisected and both halves go back to 1.
Sampled points are tried on every box first: a cheap way to find counterexamples early.
A network that also reads inputs computed from the state (core.network's closest-approach
inputs) is verified on lifted boxes: the state box with interval bounds of those inputs beside
it (`verify_box(..., lift=...)`), sound but looser, so such boxes split more often.

ROS-free and torch-free: the network arrives as numpy weights (see `ReluNetwork`).
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from acas_dqn_ros.core.network import relu_mlp_forward

@dataclass
class ReluNetwork:
    """y = W[-1] relu(... relu(W[0] x + b[0]) ...) + b[-1], x in normalized input units."""

    weights: list[np.ndarray]
    biases: list[np.ndarray]

    def __post_init__(self) -> None:
        self.weights = [np.asarray(w, dtype=np.float64) for w in self.weights]
        self.biases = [np.asarray(b, dtype=np.float64).reshape(-1) for b in self.biases]
        for k, (w, b) in enumerate(zip(self.weights, self.biases)):
            if w.ndim != 2 or w.shape[0] != b.shape[0]:
                raise ValueError(f"layer {k}: weight {w.shape} and bias {b.shape} do not match")
            if k and w.shape[1] != self.weights[k - 1].shape[0]:
                raise ValueError(f"layer {k}: input width {w.shape[1]} != previous output {self.weights[k - 1].shape[0]}")

    @property
    def input_dim(self) -> int:
        return self.weights[0].shape[1]

    @property
    def n_relus(self) -> int:
        return sum(w.shape[0] for w in self.weights[:-1])

    def forward(self, x: np.ndarray, active: list | None = None) -> np.ndarray:
        return relu_mlp_forward(self.weights, self.biases, x, active)

    def with_output_map(self, out_matrix: np.ndarray, out_offset: np.ndarray) -> "ReluNetwork":
        """The same network followed by y' = out_matrix y + out_offset (folded into the last layer)."""
        m = np.asarray(out_matrix, dtype=np.float64)
        return ReluNetwork(self.weights[:-1] + [m @ self.weights[-1]],
                           self.biases[:-1] + [m @ self.biases[-1] + np.asarray(out_offset, dtype=np.float64)])


@dataclass
class Case:
    """One way to violate a claim: D y + d >= 0 (every row), y the network's outputs."""

    matrix: np.ndarray
    offset: np.ndarray
    label: str


# ----------------------------------------------------------------------------- bounds
def _relax(lo: np.ndarray, hi: np.ndarray):
    """Linear relaxation of relu on [lo, hi]: lower slope, upper slope, upper intercept."""
    active, inactive = lo >= 0.0, hi <= 0.0
    unstable = ~(active | inactive)
    upper_slope = np.where(active, 1.0, 0.0)
    upper_icpt = np.zeros_like(lo)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = hi / (hi - lo)
    upper_slope = np.where(unstable, s, upper_slope)
    upper_icpt = np.where(unstable, -s * lo, upper_icpt)
    lower_slope = np.where(active, 1.0, np.where(unstable & (hi > -lo), 1.0, 0.0))
    return lower_slope, upper_slope, upper_icpt


def _lower_bound(net: ReluNetwork, relaxations, coef: np.ndarray, const: np.ndarray, layer: int,
                 x_lo: np.ndarray, x_hi: np.ndarray) -> np.ndarray:
    """Lower bound over the box of coef @ z_layer + const, z_layer the pre-activation of layer
    `layer` (the output layer included), by back-substitution through the relaxed ReLUs."""
    a, c = coef, const.astype(np.float64).copy()
    for i in range(layer, -1, -1):
        c = c + a @ net.biases[i]
        a = a @ net.weights[i]
        if i == 0:
            break
        lower_slope, upper_slope, upper_icpt = relaxations[i - 1]
        pos, neg = np.maximum(a, 0.0), np.minimum(a, 0.0)
        c = c + neg @ upper_icpt
        a = pos * lower_slope + neg * upper_slope
    return c + np.maximum(a, 0.0) @ x_lo + np.minimum(a, 0.0) @ x_hi


@dataclass
class Bounds:
    pre: list[tuple[np.ndarray, np.ndarray]]  # per hidden layer (lo, hi) of the pre-activations
    relaxations: list

    @property
    def unstable(self) -> int:
        return int(sum(np.count_nonzero((lo < 0) & (hi > 0)) for lo, hi in self.pre))


def hidden_bounds(net: ReluNetwork, x_lo: np.ndarray, x_hi: np.ndarray) -> Bounds:
    pre, relaxations = [], []
    for k in range(len(net.weights) - 1):
        n = net.weights[k].shape[0]
        eye = np.eye(n)
        lo = _lower_bound(net, relaxations, eye, np.zeros(n), k, x_lo, x_hi)
        hi = -_lower_bound(net, relaxations, -eye, np.zeros(n), k, x_lo, x_hi)
        pre.append((lo, hi))
        relaxations.append(_relax(lo, hi))
    return Bounds(pre, relaxations)


def case_upper_bounds(net: ReluNetwork, bounds: Bounds, case: Case, x_lo, x_hi) -> np.ndarray:
    """Upper bound over the box of each row of D y + d."""
    last = len(net.weights) - 1
    return -_lower_bound(net, bounds.relaxations, -case.matrix, -case.offset, last, x_lo, x_hi)


# ------------------------------------------------------------------------------- MILP
def solve_case_milp(net: ReluNetwork, bounds: Bounds, case: Case, x_lo, x_hi, time_limit_s: float,
                    margin: float = 0.0, threads: int = 1):
    """Decide exactly whether some x in the box satisfies D y + d >= margin.

    Returns ("infeasible", None), ("feasible", x) or ("timeout", None)."""
    import highspy

    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    h.setOptionValue("time_limit", float(max(time_limit_s, 0.01)))
    h.setOptionValue("threads", int(threads))
    h.setOptionValue("mip_feasibility_tolerance", 1e-7)
    inf = highspy.kHighsInf
    n_cols = 0

    def add_cols(lo, hi):
        nonlocal n_cols
        lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
        h.addVars(len(lo), lo, hi)
        idx = np.arange(n_cols, n_cols + len(lo), dtype=np.int32)
        n_cols += len(lo)
        return idx

    rows_lo, rows_hi, starts, indices, values = [], [], [], [], []

    def add_row(idx, coefs, lo, hi):
        keep = coefs != 0.0
        starts.append(sum(len(i) for i in indices))
        indices.append(np.asarray(idx, dtype=np.int32)[keep])
        values.append(np.asarray(coefs, dtype=np.float64)[keep])
        rows_lo.append(lo)
        rows_hi.append(hi)

    x_idx = add_cols(x_lo, x_hi)
    prev_idx = x_idx
    binaries = []
    for k in range(len(net.weights) - 1):
        w, b = net.weights[k], net.biases[k]
        lo, hi = bounds.pre[k]
        active, inactive = lo >= 0.0, hi <= 0.0
        unstable = ~(active | inactive)
        y_hi = np.maximum(hi, 0.0)
        y_idx = add_cols(np.zeros(len(lo)), y_hi)
        s_idx = add_cols(np.zeros(int(unstable.sum())), np.ones(int(unstable.sum())))
        binaries.append(s_idx)
        u_pos = 0
        for j in range(len(lo)):
            wz = w[j]  # z_j = wz @ prev + b_j
            if inactive[j]:
                continue  # its column is fixed at 0 by its bounds
            if active[j]:  # y - wz.prev = b
                add_row(np.concatenate([[y_idx[j]], prev_idx]), np.concatenate([[1.0], -wz]), b[j], b[j])
                continue
            s = s_idx[u_pos]
            u_pos += 1
            # y >= z:  y - wz.prev >= b
            add_row(np.concatenate([[y_idx[j]], prev_idx]), np.concatenate([[1.0], -wz]), b[j], inf)
            # y <= z - l (1 - s):  y - wz.prev - l s <= b - l
            add_row(np.concatenate([[y_idx[j], s], prev_idx]), np.concatenate([[1.0, -lo[j]], -wz]), -inf, b[j] - lo[j])
            # y <= u s
            add_row([y_idx[j], s], np.array([1.0, -hi[j]]), -inf, 0.0)
        prev_idx = y_idx
    # the case on the outputs: D (W h + b) + d >= margin
    w, b = net.weights[-1], net.biases[-1]
    rows = case.matrix @ w
    rhs = margin - case.offset - case.matrix @ b
    for r in range(rows.shape[0]):
        add_row(prev_idx, rows[r], rhs[r], inf)
    nnz = int(sum(len(i) for i in indices))
    h.addRows(len(rows_lo), np.asarray(rows_lo), np.asarray(rows_hi), nnz, np.asarray(starts, dtype=np.int32),
              np.concatenate(indices).astype(np.int32), np.concatenate(values))
    all_bin = np.concatenate(binaries) if binaries else np.zeros(0, dtype=np.int32)
    if len(all_bin):
        h.changeColsIntegrality(len(all_bin), all_bin.astype(np.int32),
                                np.full(len(all_bin), highspy.HighsVarType.kInteger.value, dtype=np.uint8))
    h.run()
    status = h.getModelStatus()
    if status == highspy.HighsModelStatus.kInfeasible:
        return "infeasible", None
    if status == highspy.HighsModelStatus.kOptimal:
        sol = np.asarray(h.getSolution().col_value)
        return "feasible", np.clip(sol[x_idx], x_lo, x_hi)
    return "timeout", None


# ----------------------------------------------------------------------------- attack
def attack_case(net: ReluNetwork, case: Case, x_lo, x_hi, rng: np.random.Generator, starts: int = 256,
                steps: int = 40) -> np.ndarray:
    """Projected gradient ascent on min_i (D y + d)_i from random starts in the box: the
    points most likely to satisfy the case (candidates, checked by the caller)."""
    width = np.maximum(x_hi - x_lo, 0.0)
    x = rng.uniform(x_lo, x_hi, size=(starts, len(x_lo)))
    step = width / 10.0
    for k in range(steps):
        acts: list = []
        rows = net.forward(x, acts) @ case.matrix.T + case.offset
        worst = np.argmin(rows, axis=1)
        g = case.matrix[worst] @ net.weights[-1]  # d row / d h_last, per start
        for i in range(len(net.weights) - 2, -1, -1):
            g = (g * acts[i]) @ net.weights[i]
        x = np.clip(x + step * np.sign(g), x_lo, x_hi)
        if k % 10 == 9:
            step = step / 2.0
    return x


# ----------------------------------------------------------------------------- driver
@dataclass
class VerifyOptions:
    time_limit_s: float = 60.0
    """Wall-clock limit for one claim over all its boxes; past it the answer is unknown."""
    milp_max_unstable: int = 20
    """Solve a box as a MILP once its bounds leave at most this many unstable ReLUs."""
    milp_time_limit_s: float = 3.0
    """Time limit of one MILP; a box whose MILP runs out is split instead."""
    samples_per_box: int = 32
    """Random states tried on every box before bounding it (finds counterexamples early)."""
    root_samples: int = 20000
    """Random states tried on the whole box first."""
    max_depth: int = 40
    """Bisections of one root box before giving up on it (answer unknown)."""
    seed: int = 0
    table_depth: int = 12
    """Score tables: halvings of a piece of one grid cell before it is left unknown."""
    tolerance: float = 1e-5
    """A proof covers every state within this many Q units of a violation too, so the float32
    network (whose rounding is far below it) cannot differ from the exact arithmetic proven."""


@dataclass
class BoxResult:
    verdict: str
    counterexample: np.ndarray | None = None  # normalized input
    case: str = ""
    boxes: int = 0
    milps: int = 0
    proven_fraction: float = 0.0
    """Share of the box's volume proven (1 when proven; what an unknown still covers)."""
    note: str = ""


def verify_box(net: ReluNetwork, cases: list[Case], x_lo, x_hi, is_violation, options: VerifyOptions,
               deadline: float | None = None, lift=None, meets=None) -> BoxResult:
    """Decide whether any case holds somewhere in the box [x_lo, x_hi] (normalized inputs).

    `is_violation(x (N, d)) -> bool (N,)` is the ground truth on concrete points (the real
    network and decision rule): every counterexample returned satisfies it.

    `lift(lo, hi) -> (u_lo, u_hi)`, for a network whose MLP reads inputs computed from the
    state (the closest-approach inputs): the box of the MLP's input (the d normalized inputs,
    then bounds of the computed ones over the box). The bounds and the MILP then run on that
    box, which holds every state of the box and more (the computed inputs move there as if
    free), so a refutation is still a proof; a MILP point is only a candidate, checked through
    `is_violation` on its d inputs, and the box is split on those d inputs when it is not one.

    `meets(lo, hi) -> bool`, for a network that answers only part of the input space (a folded
    one's side): False where the box holds none of it, so nothing there needs proving (a sound
    test: True whenever the box may hold some)."""
    rng = np.random.default_rng(options.seed)
    x_lo, x_hi = np.asarray(x_lo, dtype=np.float64), np.asarray(x_hi, dtype=np.float64)
    d = len(x_lo)
    lifted = lift if lift is not None else (lambda lo, hi: (lo, hi))
    root_volume = float(np.prod(np.maximum(x_hi - x_lo, 1e-12)))
    deadline = deadline if deadline is not None else time.monotonic() + options.time_limit_s
    stack = [(x_lo, x_hi, 0, list(range(len(cases))))]
    result = BoxResult("proven")
    if options.root_samples:
        pts = [rng.uniform(x_lo, x_hi, size=(options.root_samples, d))]
        u_lo, u_hi = lifted(x_lo, x_hi)
        pts += [attack_case(net, c, u_lo, u_hi, rng)[:, :d] for c in cases]
        pts = np.vstack(pts)
        bad = is_violation(pts)
        if bad.any():
            result.verdict, result.counterexample, result.case = "counterexample", pts[np.argmax(bad)], "sampled"
            result.boxes = 1
            return result
    proven_volume, gave_up = 0.0, 0
    sensitivity = np.abs(net.weights[0]).sum(axis=0)
    corners = ((np.arange(2 ** d)[:, None] >> np.arange(d)) & 1).astype(bool)

    def split_dimension(lo, hi, u_lo, u_hi) -> int:
        """The input to halve: the one whose halving shrinks the first layer's input box most,
        each input's width weighted by the first layer's weights on it; a computed input's
        width shrinks with whichever state inputs it depends on, so each candidate halving
        is lifted and measured."""
        gain = (hi - lo) / 2.0 * sensitivity[:d]
        if lift is not None:
            for j in range(d):
                mid = (lo[j] + hi[j]) / 2.0
                halves_hi, halves_lo = hi.copy(), lo.copy()
                halves_hi[j], halves_lo[j] = mid, mid
                a_lo, a_hi = lifted(lo, halves_hi)
                b_lo, b_hi = lifted(halves_lo, hi)
                narrower = np.maximum(a_hi[d:] - a_lo[d:], b_hi[d:] - b_lo[d:])
                gain[j] += float(((u_hi[d:] - u_lo[d:]) - narrower) @ sensitivity[d:])
        return int(np.argmax(gain))
    while stack:
        if time.monotonic() > deadline:
            result.verdict, result.note = "unknown", "time limit"
            break
        lo, hi, depth, open_cases = stack.pop()
        result.boxes += 1
        if meets is not None and not meets(lo, hi):
            proven_volume += float(np.prod(np.maximum(hi - lo, 1e-12)))
            continue
        # 1. concrete points: the centre, the corners' neighbourhood by chance (lifted: the corners
        # too, where the computed inputs take their extremes and a violation's sliver may sit)
        pts = [(lo + hi) / 2.0, rng.uniform(lo, hi, size=(options.samples_per_box, len(lo)))]
        if lift is not None:
            pts.append(np.where(corners, hi, lo))
        pts = np.vstack(pts)
        bad = is_violation(pts)
        if bad.any():
            result.verdict, result.counterexample, result.case = "counterexample", pts[np.argmax(bad)], "sampled"
            break
        # 2. bounds
        u_lo, u_hi = lifted(lo, hi)
        bounds = hidden_bounds(net, u_lo, u_hi)
        tol = options.tolerance
        still = [c for c in open_cases if not (case_upper_bounds(net, bounds, cases[c], u_lo, u_hi) < -tol).any()]
        if not still:
            proven_volume += float(np.prod(np.maximum(hi - lo, 1e-12)))
            continue
        # 3. exact, when small enough
        if bounds.unstable <= options.milp_max_unstable:
            undecided = []
            for c in still:
                left = max(0.0, deadline - time.monotonic())
                status, u = solve_case_milp(net, bounds, cases[c], u_lo, u_hi, min(options.milp_time_limit_s, left),
                                            margin=-tol)
                result.milps += 1
                if status == "feasible":
                    x = u[:d]
                    if is_violation(x[None, :])[0]:
                        result.verdict, result.counterexample, result.case = "counterexample", x, cases[c].label
                        break
                    # a tie or a rounding artefact (or, lifted, a point of the lifted box only): look
                    # for a clear one; none, and the box is split (lifted: its bounds tighten)
                    status, u = solve_case_milp(net, bounds, cases[c], u_lo, u_hi,
                                                min(options.milp_time_limit_s, max(0.0, deadline - time.monotonic())),
                                                margin=tol)
                    result.milps += 1
                    x = u[:d] if u is not None else None
                    if status == "feasible" and is_violation(x[None, :])[0]:
                        result.verdict, result.counterexample, result.case = "counterexample", x, cases[c].label
                        break
                    if status == "infeasible":  # only near-ties: exact arithmetic cannot settle float32
                        result.verdict = "unknown"
                        result.note = f"states within {tol:g} of a violation, none beyond it (near-ties)"
                        gave_up += 1
                        continue
                    undecided.append(c)
                elif status == "timeout":
                    undecided.append(c)
            if result.verdict == "counterexample":
                break
            if not undecided:
                proven_volume += float(np.prod(np.maximum(hi - lo, 1e-12)))
                continue
            still = undecided
        if depth >= options.max_depth:
            gave_up += 1
            result.verdict, result.note = "unknown", f"box too hard at depth {depth}"
            break
        dim = split_dimension(lo, hi, u_lo, u_hi)
        mid = (lo[dim] + hi[dim]) / 2.0
        hi_a, lo_b = hi.copy(), lo.copy()
        hi_a[dim], lo_b[dim] = mid, mid
        stack.append((lo_b, hi, depth + 1, still))
        stack.append((lo, hi_a, depth + 1, still))
    if gave_up and result.verdict == "proven":
        result.verdict = "unknown"
    result.proven_fraction = min(1.0, proven_volume / root_volume) if result.verdict != "proven" else 1.0
    return result
