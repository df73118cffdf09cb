"""The Q-network: a fully connected ReLU network with the state normalization inside.

It takes raw SI states in the order of `actions.STATE_NAMES` and returns one value per
output: a Q-value per action in the paper's order (memoryless, 6 outputs), or the value
G(s, m) of each next mode (coherent, 10 outputs; see `core.advisor`). Keeping the normalization in the module means the weights
file, the ONNX graph and every caller agree on it by construction.

Two options a weights file records in its architecture:

- periodic inputs: the bearing and the relative heading are angles, and a network that reads
  them raw sees +pi and -pi (the same direction) as the two ends of its input box. From
  directly behind (theta = +-pi) or head-on (psi = +-pi) a state's noise flips it between the
  ends, and the distilled networks decided differently on each (docs/results.md). A periodic
  input enters as the pair (c, s) of a triangle wave (c = 1 - 2|a|/pi, s its quarter-period
  shift): continuous around the circle, one to one, and piecewise linear with breaks at 0 and
  +-pi/2, so the whole network stays a plain ReLU MLP over the normalized inputs
  (`relu_mlp_layers`: four fixed ReLU units per angle, two per other input, in front), which
  the ONNX and NNet exports and the verifier read unchanged.
- kinds: the outputs of n_kinds policies side by side (kind-major), one per intruder kind of
  a QMDP over the kind (core.kind_belief), mixed per intruder by the belief. Exports and the
  verifier see the mixture at the prior (`relu_mlp_layers`).

And a third, the one that is not piecewise linear:

- closest-approach inputs: the straight-line time to the closest approach, the signed miss of
  the relative track and the closing speed (`closest_approach_inputs`), computed from the five
  horizontal states and read beside them: time-based coordinates, in which a slow overtake
  (a thin pit in range, bearing, relative heading and speeds) is a plain region (miss near 0,
  time 30-80 s). The network is then a ReLU MLP over the normalized inputs *and* these three
  (`relu_mlp_layers`, `mlp_inputs`): the ONNX export computes them in its graph, the NNet and
  VNN-LIB exports take them as inputs after the states, and the verifier bounds them over each
  box (`closest_approach_bounds`). Measured, they did not fit that pit deeper
  (docs/results.md, "The closest-approach inputs as a network option").

And a fourth, on the outside of the MLP:

- the mirror fold (`mirror_fold="miss"`): the encounter model is left/right symmetric (a state
  mirrored, bearing and relative heading negated, has its outputs mirrored: `output_mirror`,
  the permutation of core.advisor's OutputSpace.mirror). Exactly behind on the ownship's
  heading is the mirror's fixed point, where the value of each turn steps (away from the side
  the intruder passes is good, toward it bad), and an MLP over both sides rounds the step off
  and holds STRAIGHT there. Folded, the MLP (`side_forward`) is fitted and asked only on states
  whose straight-line miss is >= 0 (`fold_states`): a state with a negative miss is answered as
  the mirror of its mirror image, so the step is the fold itself, exact. `forward` is the
  folded function. The fold's side is decided in float64 from the raw state
  (`mirror_fold_rows`) by every numpy path (the policy, the verifier); the torch `forward`
  decides it in its input's dtype, which can differ where the miss is within float32 rounding
  of 0 (under a millimetre), where the folded function steps anyway.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np
import torch
from torch import nn

from .actions import NUM_ACTIONS, PSI, STATE_DIM, THETA


def normalize_states(raw, state_mean, state_range):
    """Raw SI states to the network's input units (numpy or torch)."""
    return (raw - state_mean) / state_range


def denormalize_states(normalized, state_mean, state_range):
    """The network's input units back to raw SI states."""
    return normalized * state_range + state_mean


def relu_mlp_forward(weights: Sequence[np.ndarray], biases: Sequence[np.ndarray], x: np.ndarray,
                     active: list | None = None) -> np.ndarray:
    """The numpy forward pass of a ReLU MLP (float64): y = W[-1] relu(... relu(W[0] x + b[0]) ...)
    + b[-1]; every consumer of exported weights (NNet files, the verifier) uses this one.
    With `active` a list, each hidden layer's ReLU on/off mask is appended to it."""
    h = np.asarray(x, dtype=np.float64)
    for w, b in zip(weights[:-1], biases[:-1]):
        z = h @ w.T + b
        if active is not None:
            active.append(z > 0)
        h = np.maximum(z, 0.0)
    return h @ weights[-1].T + biases[-1]


PERIODIC_INPUT_NAMES = ("theta_rad", "psi_rad")
"""The inputs that are angles (may enter a network periodically)."""
HALF_PI = np.pi / 2.0


def periodic_pair(angle_rad):
    """(c, s) of an angle (torch or numpy): c = 1 - 2|a|/pi, s = 2/pi (a - 2 relu(a - pi/2) + 2
    relu(-a - pi/2)): 1, 0 at a = 0, 0, 1 at pi/2, -1, 0 at +-pi; equal at +pi and -pi."""
    if isinstance(angle_rad, torch.Tensor):
        relu, absolute = torch.relu, torch.abs
    else:
        angle_rad = np.asarray(angle_rad, dtype=np.float64)
        relu, absolute = (lambda v: np.maximum(v, 0.0)), np.abs
    c = 1.0 - absolute(angle_rad) / HALF_PI
    s = (angle_rad - 2.0 * relu(angle_rad - HALF_PI) + 2.0 * relu(-angle_rad - HALF_PI)) / HALF_PI
    return c, s


CLOSEST_APPROACH_INPUTS = (
    {"name": "t_cpa_s", "scale": 60.0, "clip": [0.0, 120.0]},
    {"name": "cpa_miss_m", "scale": 1000.0, "clip": [-1500.0, 1500.0]},
    {"name": "closing_speed_mps", "scale": 40.0, "clip": None},
)
"""The closest-approach inputs as a weights file records them: each value is clipped (None:
not) and divided by its scale before the network reads it. t_cpa_s is 0 for a diverging
pair; cpa_miss_m is the signed distance of the relative track's line from the ownship, positive
where the line of sight to the intruder turns counter-clockwise (left) as it passes."""
CLOSEST_APPROACH_SCALES = np.array([spec["scale"] for spec in CLOSEST_APPROACH_INPUTS])
"""Their scales (s, m, m/s): the network reads value / scale; the NNet and VNN-LIB inputs are SI."""
RELATIVE_SPEED_FLOOR_SQ = 1e-3
"""(m/s)^2 added to the relative speed's square: the time and the miss stay finite for two
aircraft flying the same velocity (the time is then 0 or clipped, the miss clipped)."""


def closest_approach_raw(states):
    """(time to CPA s, miss m, closing speed m/s), each (N,), unclipped, from raw states
    (range, theta, psi, v_own, v_int first; numpy or torch). The straight-line relative track:
    d(range)/dt = v_int cos(psi - theta) - v_own cos(theta), the across-track rate v_int
    sin(psi - theta) + v_own sin(theta); time = -range along / |v|^2 (0 when diverging),
    miss = range across / |v|, closing = -along."""
    if isinstance(states, torch.Tensor):
        cos, sin, sqrt, relu = torch.cos, torch.sin, torch.sqrt, torch.relu
    else:
        states = np.asarray(states)
        cos, sin, sqrt, relu = np.cos, np.sin, np.sqrt, (lambda v: np.maximum(v, 0.0))
    r, theta, psi, v_own, v_int = (states[:, i] for i in range(5))
    along = v_int * cos(psi - theta) - v_own * cos(theta)
    across = v_int * sin(psi - theta) + v_own * sin(theta)
    vx, vy = v_int * cos(psi) - v_own, v_int * sin(psi)
    speed_sq = vx * vx + vy * vy + RELATIVE_SPEED_FLOOR_SQ
    return relu(-r * along) / speed_sq, r * across / sqrt(speed_sq), -along


def closest_approach_inputs(states):
    """(N, 3): the closest-approach inputs as the network reads them (clipped, scaled; numpy or
    torch, the dtype of the states)."""
    columns = []
    for value, spec in zip(closest_approach_raw(states), CLOSEST_APPROACH_INPUTS):
        if spec["clip"] is not None:
            lo, hi = spec["clip"]
            value = torch.clamp(value, lo, hi) if isinstance(value, torch.Tensor) else np.clip(value, lo, hi)
        columns.append(value / spec["scale"])
    return torch.stack(columns, dim=1) if isinstance(states, torch.Tensor) else np.stack(columns, axis=1)


def _cos_interval(lo: float, hi: float) -> tuple[float, float]:
    """Exact range of cos over [lo, hi] (rad)."""
    if hi - lo >= 2.0 * np.pi:
        return -1.0, 1.0
    values = [np.cos(lo), np.cos(hi)]
    k = np.ceil(lo / np.pi)
    while k * np.pi <= hi:  # the extrema of cos at multiples of pi inside the interval
        values.append(1.0 if int(k) % 2 == 0 else -1.0)
        k += 1
    return min(values), max(values)


def _sin_interval(lo: float, hi: float) -> tuple[float, float]:
    return _cos_interval(lo - HALF_PI, hi - HALF_PI)


def _mul(a: tuple[float, float], b: tuple[float, float]) -> tuple[float, float]:
    products = (a[0] * b[0], a[0] * b[1], a[1] * b[0], a[1] * b[1])
    return min(products), max(products)


def _add(a, b):
    return a[0] + b[0], a[1] + b[1]


def _square(a):
    lo, hi = a
    if lo >= 0.0:
        return lo * lo, hi * hi
    if hi <= 0.0:
        return hi * hi, lo * lo
    return 0.0, max(lo * lo, hi * hi)


def _divide_by_positive(a, b):
    """a / b with b > 0."""
    return min(a[0] / b[0], a[0] / b[1]), max(a[1] / b[0], a[1] / b[1])


def closest_approach_bounds(raw_lo, raw_hi) -> tuple[np.ndarray, np.ndarray]:
    """Bounds (lo, hi) (3,) of `closest_approach_inputs` over the box of raw states [raw_lo,
    raw_hi] (range m >= 0, angles rad, speeds m/s >= 0; further columns ignored), by interval
    arithmetic on the formulas of closest_approach_raw: sound (every state in the box has its
    inputs inside), not tight (the dependencies between the factors are dropped), and tighter
    as the box shrinks. Widened by a relative 1e-6 against rounding."""
    r, theta, psi, v_own, v_int = ((float(raw_lo[i]), float(raw_hi[i])) for i in range(5))
    along = _add(_mul(v_int, _cos_interval(psi[0] - theta[1], psi[1] - theta[0])),
                 _mul((-v_own[1], -v_own[0]), _cos_interval(*theta)))
    across = _add(_mul(v_int, _sin_interval(psi[0] - theta[1], psi[1] - theta[0])),
                  _mul(v_own, _sin_interval(*theta)))
    vx = _add(_mul(v_int, _cos_interval(*psi)), (-v_own[1], -v_own[0]))
    vy = _mul(v_int, _sin_interval(*psi))
    speed_sq = _add(_add(_square(vx), _square(vy)), (RELATIVE_SPEED_FLOOR_SQ, RELATIVE_SPEED_FLOOR_SQ))
    speed = (np.sqrt(speed_sq[0]), np.sqrt(speed_sq[1]))
    time = _divide_by_positive(_mul(r, (max(-along[1], 0.0), max(-along[0], 0.0))), speed_sq)
    miss = _divide_by_positive(_mul(r, across), speed)
    closing = (-along[1], -along[0])
    lo, hi = [], []
    for (a, b), spec in zip((time, miss, closing), CLOSEST_APPROACH_INPUTS):
        if spec["clip"] is not None:
            a, b = np.clip(a, *spec["clip"]), np.clip(b, *spec["clip"])
        slack = 1e-6 * max(abs(a), abs(b), 1.0)
        lo.append((a - slack) / spec["scale"])
        hi.append((b + slack) / spec["scale"])
    return np.array(lo), np.array(hi)


def closest_approach_bounds_si(raw_lo, raw_hi) -> tuple[np.ndarray, np.ndarray]:
    """`closest_approach_bounds` in SI (s, m, m/s), as the NNet and VNN-LIB exports take them."""
    lo, hi = closest_approach_bounds(raw_lo, raw_hi)
    return lo * CLOSEST_APPROACH_SCALES, hi * CLOSEST_APPROACH_SCALES


MIRROR_FOLDS = ("miss",)
"""The mirror folds a network may record: "miss", by the sign of the straight-line miss."""


def mirror_fold_rows(states):
    """The rows the miss fold mirrors (bool (N,)): those whose straight-line miss
    (closest_approach_raw) is negative (numpy: decided in float64, whatever the states' dtype;
    torch: in the tensor's dtype). The miss is range x across / |v| with |v| > 0, so its sign is
    that of range x across, computed here as closest_approach_raw computes it: the same rows,
    for a third of the sines."""
    if isinstance(states, torch.Tensor):
        sin = torch.sin
    else:
        states, sin = np.asarray(states, dtype=np.float64), np.sin
    r, theta, psi, v_own, v_int = (states[:, i] for i in range(5))
    return r * (v_int * sin(psi - theta) + v_own * sin(theta)) < 0


def mirror_states(states, rows):
    """The states with the given rows mirrored (bearing and relative heading negated); numpy
    states are changed in place and returned, torch ones copied."""
    if isinstance(states, torch.Tensor):
        sign = torch.ones(states.shape[1], dtype=states.dtype)
        sign[THETA] = sign[PSI] = -1.0
        return torch.where(rows[:, None], states * sign, states)
    states[rows, THETA] *= -1.0
    states[rows, PSI] *= -1.0
    return states


def fold_states(states: np.ndarray) -> np.ndarray:
    """Raw states (numpy) folded onto the side the miss fold fits: the rows with a negative
    miss mirrored, in place (the distillation's draws)."""
    return mirror_states(states, mirror_fold_rows(states))


def kind_major_permutation(output_mirror: Sequence[int], n_kinds: int) -> np.ndarray:
    """One kind's output permutation applied to each of n_kinds kind-major blocks."""
    perm = np.asarray(output_mirror, dtype=np.int64)
    return np.concatenate([perm + k * len(perm) for k in range(n_kinds)])


class QNetwork(nn.Module):
    def __init__(self, hidden_sizes: Sequence[int], state_mean: Sequence[float],
                 state_range: Sequence[float], n_outputs: int = NUM_ACTIONS, input_dim: int = STATE_DIM,
                 periodic_inputs: Sequence[int] = (), n_kinds: int = 1, kind_prior: float | None = None,
                 closest_approach: bool = False, mirror_fold: str | None = None,
                 output_mirror: Sequence[int] | None = None):
        super().__init__()
        self.n_outputs = int(n_outputs)
        # the five horizontal inputs, then tau_s for an altitude-aware (3-D) policy
        self.input_dim = int(input_dim)
        self.hidden_sizes = tuple(int(h) for h in hidden_sizes)
        if not self.hidden_sizes or min(self.hidden_sizes) < 1:
            raise ValueError(f"hidden_sizes must be a non-empty list of positive ints, got {hidden_sizes}")
        self.periodic_inputs = tuple(sorted(int(i) for i in periodic_inputs))
        if len(set(self.periodic_inputs)) != len(self.periodic_inputs) or any(
                not 0 <= i < self.input_dim for i in self.periodic_inputs):
            raise ValueError(f"periodic_inputs must be distinct input indices, got {periodic_inputs}")
        self.n_kinds = int(n_kinds)
        if self.n_kinds not in (1, 2) or self.n_outputs % self.n_kinds:
            raise ValueError(f"{n_outputs} outputs do not split into {n_kinds} kinds (1 or 2)")
        if self.n_kinds > 1 and (kind_prior is None or not 0.0 < kind_prior < 1.0):
            raise ValueError(f"a network of {n_kinds} kinds needs its prior share of the first in (0, 1), "
                             f"got {kind_prior}")
        self.kind_prior = None if self.n_kinds == 1 else float(kind_prior)
        self.closest_approach = bool(closest_approach)
        if mirror_fold is not None and mirror_fold not in MIRROR_FOLDS:
            raise ValueError(f"unknown mirror fold {mirror_fold!r}; this code folds by {list(MIRROR_FOLDS)}")
        self.mirror_fold = mirror_fold
        self.output_mirror = None
        if mirror_fold is not None:
            k = self.n_outputs // self.n_kinds
            if output_mirror is None or sorted(int(i) for i in output_mirror) != list(range(k)):
                raise ValueError(f"a folded network needs its outputs' mirror, a permutation of {k} outputs "
                                 f"(got {output_mirror})")
            self.output_mirror = tuple(int(i) for i in output_mirror)
        self.register_buffer("state_mean", torch.as_tensor(state_mean, dtype=torch.float32).reshape(self.input_dim))
        self.register_buffer("state_range", torch.as_tensor(state_range, dtype=torch.float32).reshape(self.input_dim))
        layers: list[nn.Module] = []
        # a periodic input is a pair; the closest-approach inputs come last
        width = self.input_dim + len(self.periodic_inputs) + (len(CLOSEST_APPROACH_INPUTS) if self.closest_approach else 0)
        for h in self.hidden_sizes:
            layers += [nn.Linear(width, h), nn.ReLU()]
            width = h
        layers.append(nn.Linear(width, self.n_outputs))
        self.layers = nn.Sequential(*layers)

    @property
    def n_policy_outputs(self) -> int:
        """Outputs of one kind (the policy's output space)."""
        return self.n_outputs // self.n_kinds

    @property
    def mlp_input_dim(self) -> int:
        """Width of the input of the plain ReLU MLP of `relu_mlp_layers`: the normalized inputs,
        then the closest-approach inputs when the network reads them."""
        return self.input_dim + (len(CLOSEST_APPROACH_INPUTS) if self.closest_approach else 0)

    def mlp_inputs(self, raw: np.ndarray, dtype=np.float64) -> np.ndarray:
        """The input of the plain ReLU MLP of `relu_mlp_layers` for raw states (numpy)."""
        raw = np.asarray(raw, dtype=dtype)
        x = normalize_states(raw, self.state_mean.numpy().astype(dtype), self.state_range.numpy().astype(dtype))
        if self.closest_approach:
            x = np.concatenate([x, closest_approach_inputs(raw).astype(dtype)], axis=1)
        return x

    def features(self, state: torch.Tensor) -> torch.Tensor:
        """The first learned layer's inputs: the normalized states, each periodic input as its
        pair in its place, then the closest-approach inputs when the network reads them."""
        x = normalize_states(state, self.state_mean, self.state_range)
        if self.periodic_inputs:
            columns = []
            for i in range(self.input_dim):
                if i in self.periodic_inputs:
                    columns.extend(periodic_pair(state[:, i]))
                else:
                    columns.append(x[:, i])
            x = torch.stack(columns, dim=1)
        if self.closest_approach:
            x = torch.cat([x, closest_approach_inputs(state)], dim=1)
        return x

    def side_forward(self, state: torch.Tensor) -> torch.Tensor:
        """The MLP itself: for a folded network, its answer on the side it fits (miss >= 0)."""
        return self.layers(self.features(state))

    def forward(self, state: torch.Tensor) -> torch.Tensor:
        if self.mirror_fold is None:
            return self.side_forward(state)
        rows = mirror_fold_rows(state)
        out = self.side_forward(mirror_states(state, rows))
        perm = torch.as_tensor(self.output_permutation())
        return torch.where(rows[:, None], out[:, perm], out)

    def output_permutation(self) -> np.ndarray:
        """The mirror of every output (kind-major), for a folded network."""
        return kind_major_permutation(self.output_mirror, self.n_kinds)

    def encoding_layers(self) -> tuple[tuple[np.ndarray, np.ndarray], np.ndarray, np.ndarray]:
        """The periodic encoding as a ReLU layer on the MLP's input (`mlp_input_dim`: the
        normalized inputs, then the closest-approach ones) and its readout: ((W, b) of the
        units, E, e) with features = E relu(W x + b) + e (float64, exact)."""
        mean = self.state_mean.double().numpy()
        scale = self.state_range.double().numpy()
        rows, biases, readout, offsets = [], [], [], []
        width = self.mlp_input_dim
        n_units = 2 * width + 2 * len(self.periodic_inputs)
        unit = 0
        for i in range(width):
            if i in self.periodic_inputs:  # a = scale x + mean: relu(a), relu(-a), relu(a - pi/2), relu(-a - pi/2)
                for sign, shift in ((1.0, 0.0), (-1.0, 0.0), (1.0, -HALF_PI), (-1.0, -HALF_PI)):
                    w = np.zeros(width)
                    w[i] = sign * scale[i]
                    rows.append(w)
                    biases.append(sign * mean[i] + shift)
                c, s = np.zeros(n_units), np.zeros(n_units)
                c[unit:unit + 2] = -1.0 / HALF_PI
                s[unit:unit + 4] = np.array([1.0, -1.0, -2.0, 2.0]) / HALF_PI
                readout += [c, s]
                offsets += [1.0, 0.0]
                unit += 4
            else:  # x = relu(x) - relu(-x)
                for sign in (1.0, -1.0):
                    w = np.zeros(width)
                    w[i] = sign
                    rows.append(w)
                    biases.append(0.0)
                f = np.zeros(n_units)
                f[unit:unit + 2] = (1.0, -1.0)
                readout.append(f)
                offsets.append(0.0)
                unit += 2
        return (np.array(rows), np.array(biases)), np.array(readout), np.array(offsets)

    def relu_mlp_layers(self, kind_share: float | None = None,
                        keep_kinds: bool = False) -> list[tuple[np.ndarray, np.ndarray]]:
        """(weight, bias) of each layer of the plain ReLU MLP over the normalized inputs (then
        the closest-approach inputs, when the network reads them: `mlp_inputs`) that
        computes this network (float64, input first): the periodic encoding folded in front,
        and for a network of two kinds its last layer mixed at kind_share, the first kind's share
        (None: its prior), to n_policy_outputs outputs (keep_kinds: every kind's outputs, as
        forward gives them). A folded network's is the MLP of its side (`side_forward`): its
        consumers fold the states and unfold the outputs around it."""
        layers = [(m.weight.detach().cpu().double().numpy(), m.bias.detach().cpu().double().numpy())
                  for m in self.linear_layers()]
        if self.periodic_inputs:
            units, readout, offsets = self.encoding_layers()
            w1, b1 = layers[0]
            layers = [units, (w1 @ readout, w1 @ offsets + b1)] + layers[1:]
        if self.n_kinds > 1 and not keep_kinds:
            share = self.kind_prior if kind_share is None else float(kind_share)
            w, b = layers[-1]
            k = self.n_policy_outputs
            mix = np.array([share, 1.0 - share])
            layers[-1] = (np.einsum("k,kow->ow", mix, w.reshape(self.n_kinds, k, -1)),
                          mix @ b.reshape(self.n_kinds, k))
        return layers

    def linear_layers(self) -> list[nn.Linear]:
        return [m for m in self.layers if isinstance(m, nn.Linear)]

    def num_parameters(self) -> int:
        return sum(p.numel() for p in self.parameters())
