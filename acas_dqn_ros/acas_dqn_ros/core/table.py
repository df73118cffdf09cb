"""The score table of Ong and Kochenderfer: Q-values on a grid, read by multilinear interpolation.

The grid is Cartesian in the intruder's position relative to the ownship (x ahead, y to the
left, metres), then relative heading and the two speeds; the table holds the Q-value of
every action at every grid point. This module is the file format and the policy, so the
evaluator and the advisory node run a table exactly like a network; the solver that fills
it (value iteration) is the trainer's `acas-solve-table`.

ROS-free, numpy only.
"""
from __future__ import annotations

import io
import json
import os
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .actions import PSI, RANGE, STATE_DIM, THETA, V_INT, V_OWN
from .advisor import output_space_from_metadata
from .weights_file import WeightsFileError, layout_metadata, validate_layout
from .config import EncounterModelConfig
from .vertical import policy_tau_s

TABLE_FORMAT_NAME = "acas-dqn-score-table"
TABLE_FORMAT_VERSION = 1
GRID_AXIS_NAMES: tuple[str, ...] = ("x_m", "y_m", "psi_rad", "v_own_mps", "v_int_mps")
"""Axes of the table grid, in storage order (C order, last axis fastest)."""


class TableFileError(WeightsFileError):
    """A score-table file that is missing, unreadable, or does not match this code."""


@dataclass(frozen=True)
class TableGridConfig:
    """Resolution of the score table; the state box itself comes from the encounter model."""

    n_xy: int = 31
    """Grid points along x and along y, each over [-xy_extent_m, xy_extent_m]."""
    xy_extent_m: float = 3000.0
    """Half-width of the square in relative position the grid covers (m)."""
    n_psi: int = 25
    """Relative headings over [-180, 180] deg, both ends included (they are the same heading)."""
    n_v_own: int = 3
    """Ownship speeds over the model's [own_speed_min_mps, own_speed_max_mps]."""
    n_v_int: int = 3
    """Intruder speeds over the model's [intruder_speed_min_mps, intruder_speed_max_mps]."""
    tau_step_s: float = 10.0
    """Altitude-aware models: tau between stored layers, over [0, tau_max_s] (s, a whole number
    of periods; the solver backs up every period and keeps these)."""
    xy_core_m: float = 0.0
    """0: x and y nodes evenly spaced. > 0: nodes at xy_core_m * sinh(u), u evenly spaced:
    spacing about xy_extent_m / n_xy * asinh(extent / core) near the ownship's axes and growing
    with the distance, so a grid that reaches a fast intruder's 60 s of look-ahead keeps the
    near field fine (m)."""
    v_own_nodes_mps: tuple[float, ...] = ()
    """Ownship speed nodes, increasing, from the envelope's lowest to its highest (empty:
    n_v_own evenly spaced); given, n_v_own is their number (m/s)."""
    v_int_nodes_mps: tuple[float, ...] = ()
    """Intruder speed nodes, as v_own_nodes_mps (m/s)."""

    def tau_layers_s(self, model_config: EncounterModelConfig) -> list[float]:
        """The tau of every stored layer: [0] for a 2-D model."""
        if not model_config.vertical:
            return [0.0]
        n = int(round(model_config.tau_max_s / self.tau_step_s))
        return [k * self.tau_step_s for k in range(n + 1)]

    def __post_init__(self) -> None:
        for name, count in (("v_own_nodes_mps", "n_v_own"), ("v_int_nodes_mps", "n_v_int")):
            nodes = tuple(float(v) for v in getattr(self, name))
            object.__setattr__(self, name, nodes)
            if nodes:
                if len(nodes) < 2 or any(b <= a for a, b in zip(nodes, nodes[1:])):
                    raise ValueError(f"grid {name} must be at least two increasing speeds (got {list(nodes)})")
                object.__setattr__(self, count, len(nodes))
        if self.xy_core_m < 0:
            raise ValueError(f"grid xy_core_m must be >= 0 (got {self.xy_core_m})")
        for name in ("n_xy", "n_psi", "n_v_own", "n_v_int"):
            if int(getattr(self, name)) < 2:
                raise ValueError(f"grid {name} must be >= 2 (got {getattr(self, name)})")
        if not self.xy_extent_m > 0:
            raise ValueError(f"grid xy_extent_m must be > 0 (got {self.xy_extent_m})")
        if not self.tau_step_s > 0:
            raise ValueError(f"grid tau_step_s must be > 0 (got {self.tau_step_s})")

    def grid(self, model_config: EncounterModelConfig) -> "UniformGrid":
        c = model_config
        lows = [-self.xy_extent_m, -self.xy_extent_m, -np.pi, c.own_speed_min_mps, c.intruder_speed_min_mps]
        highs = [self.xy_extent_m, self.xy_extent_m, np.pi, c.own_speed_max_mps, c.intruder_speed_max_mps]
        warps: list = [None] * 5
        if self.xy_core_m > 0:
            warps[0] = warps[1] = AsinhWarp(self.xy_core_m)
        for axis, nodes, who in ((3, self.v_own_nodes_mps, "own"), (4, self.v_int_nodes_mps, "intruder")):
            if nodes:
                if abs(nodes[0] - lows[axis]) > 1e-9 or abs(nodes[-1] - highs[axis]) > 1e-9:
                    raise ValueError(f"grid speed nodes {list(nodes)} must run from the model's {who} envelope "
                                     f"{lows[axis]:g} to {highs[axis]:g} m/s")
                warps[axis] = NodesWarp(nodes)
        counts = (self.n_xy, self.n_xy, self.n_psi, self.n_v_own, self.n_v_int)
        return UniformGrid(lows, highs, counts, warps)


@dataclass(frozen=True)
class AsinhWarp:
    """Grid coordinate u = asinh(x / core): nodes evenly spaced in u are fine near 0."""

    core: float

    def forward(self, x):
        return np.arcsinh(np.asarray(x, dtype=np.float64) / self.core)

    def inverse(self, u):
        return self.core * np.sinh(u)


@dataclass(frozen=True)
class NodesWarp:
    """Grid coordinate u = the fractional index of x among given nodes (piecewise linear)."""

    nodes: tuple[float, ...]

    def forward(self, x):
        return np.interp(np.asarray(x, dtype=np.float64), self.nodes, np.arange(len(self.nodes), dtype=np.float64))

    def inverse(self, u):
        return np.interp(u, np.arange(len(self.nodes), dtype=np.float64), self.nodes)


class UniformGrid:
    """A regular grid over a box, C-ordered, with multilinear interpolation weights; an axis
    with a warp (AsinhWarp, NodesWarp) is regular in the warp's coordinate, and lows and highs
    stay in the axis's own units."""

    def __init__(self, lows, highs, counts, warps=None):
        self.warps = list(warps) if warps is not None else [None] * len(counts)
        if len(self.warps) != len(counts):
            raise ValueError("one warp (or None) per grid axis")
        self.lows_physical = np.asarray(lows, dtype=np.float64)
        self.highs_physical = np.asarray(highs, dtype=np.float64)
        lows = [lo if w is None else float(w.forward(lo)) for lo, w in zip(lows, self.warps)]
        highs = [hi if w is None else float(w.forward(hi)) for hi, w in zip(highs, self.warps)]
        self.lows = np.asarray(lows, dtype=np.float64)
        self.highs = np.asarray(highs, dtype=np.float64)
        self.counts = np.asarray(counts, dtype=np.int64)
        if not (self.lows.shape == self.highs.shape == self.counts.shape) or self.lows.ndim != 1:
            raise ValueError("grid lows, highs and counts must be 1-D and of one length")
        if np.any(self.counts < 2) or np.any(self.highs <= self.lows):
            raise ValueError(f"every grid axis needs >= 2 points and high > low (counts {self.counts.tolist()})")
        self.steps = (self.highs - self.lows) / (self.counts - 1)
        self.strides = np.array([int(np.prod(self.counts[d + 1:])) for d in range(self.ndim)], dtype=np.int64)
        bits = (np.arange(2 ** self.ndim)[:, None] >> np.arange(self.ndim)[::-1]) & 1
        self._corner_bits = bits  # (2^D, D), corner c takes the upper node (1) on axis d
        self._corner_offsets = (bits * self.strides).sum(axis=1)
        self._axis_index = np.arange(self.ndim)[None, :]
        self._warped = [(d, w) for d, w in enumerate(self.warps) if w is not None]
        self._u_max = (self.counts - 1).astype(np.float64)
        self._lower_max = self.counts - 2

    @property
    def ndim(self) -> int:
        return len(self.counts)

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(int(n) for n in self.counts)

    @property
    def size(self) -> int:
        return int(np.prod(self.counts))

    def axes(self) -> list[np.ndarray]:
        """Node coordinates of every axis, in the axis's own units."""
        out = []
        for lo, hi, n, warp in zip(self.lows, self.highs, self.counts, self.warps):
            u = np.linspace(lo, hi, int(n))
            out.append(u if warp is None else warp.inverse(u))
        return out

    def axis(self, d: int) -> "UniformGrid":
        """Axis d alone, as a 1-D grid."""
        return UniformGrid([self.lows_physical[d]], [self.highs_physical[d]], [self.counts[d]], [self.warps[d]])

    def sub_grid(self, dims: int) -> "UniformGrid":
        """The first dims axes alone."""
        return UniformGrid(self.lows_physical[:dims], self.highs_physical[:dims], self.counts[:dims], self.warps[:dims])

    def points(self) -> np.ndarray:
        """Every grid point, (size, D), in storage order."""
        mesh = np.meshgrid(*self.axes(), indexing="ij")
        return np.stack([m.ravel() for m in mesh], axis=-1)

    def weights(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Flat node indices (M, 2^D) and multilinear weights (M, 2^D) of each point.

        Points outside the box are clamped onto it; non-finite coordinates count as the
        box's low corner (callers flag such states themselves).
        """
        # (an advisory cycle looks up a few states: the cost is numpy calls, so few of them)
        points = np.array(points, dtype=np.float64).reshape(-1, self.ndim)
        for d, warp in self._warped:
            points[:, d] = warp.forward(points[:, d])
        u = (points - self.lows) / self.steps
        u = np.clip(np.where(np.isfinite(u), u, 0.0), 0.0, self._u_max)
        lower = np.minimum(u.astype(np.int64), self._lower_max)  # u >= 0: truncation is floor
        frac = u - lower
        index = (lower @ self.strides)[:, None] + self._corner_offsets[None, :]
        # weight of corner c: product over axes, in axis order, of frac (upper node) or 1 - frac
        sides = np.stack((1.0 - frac, frac), axis=-1)  # (M, D, 2)
        weight = sides[:, self._axis_index, self._corner_bits].prod(axis=-1)
        return index, weight

    def interpolate(self, values: np.ndarray, points: np.ndarray) -> np.ndarray:
        """Multilinear interpolation of node values (size, ...) at points (M, D) -> (M, ...)."""
        values = np.asarray(values)
        if values.shape[:self.ndim] == self.shape:
            flat = values.reshape((self.size,) + values.shape[self.ndim:])
        elif values.shape[:1] == (self.size,):
            flat = values
        else:
            raise ValueError(f"values of shape {values.shape} do not fit a grid of shape {self.shape}")
        index, weight = self.weights(points)
        gathered = flat[index]  # (M, 2^D, ...)
        weight = weight.reshape(weight.shape + (1,) * (gathered.ndim - 2))
        return (gathered * weight).sum(axis=1)


def states_to_grid_points(states: np.ndarray) -> np.ndarray:
    """MDP states (..., 5) [range, theta, psi, v_own, v_int] -> grid coordinates (N, 5)."""
    states = np.asarray(states, dtype=np.float64).reshape(-1, STATE_DIM)
    r, theta = states[:, RANGE], states[:, THETA]
    return np.stack([r * np.cos(theta), r * np.sin(theta), states[:, PSI], states[:, V_OWN], states[:, V_INT]],
                    axis=-1)


def grid_points_to_states(points: np.ndarray) -> np.ndarray:
    """Grid coordinates (N, 5) -> MDP states (N, 5)."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 5)
    x, y = points[:, 0], points[:, 1]
    return np.stack([np.hypot(x, y), np.arctan2(y, x), points[:, 2], points[:, 3], points[:, 4]], axis=-1)


@dataclass(frozen=True)
class QuantizedCodes:
    """uint16 codes of a quantized table file and their dequantization (offset + scale * code,
    in float64, rounded to float32: the values the file stands for)."""

    codes: np.ndarray
    offset: float
    scale: float

    def values(self, codes: np.ndarray) -> np.ndarray:
        return (self.offset + self.scale * codes.astype(np.float64)).astype(np.float32)


@dataclass
class ScoreTable:
    """Policy values on a grid, with what made them: a Q-value per advisory (memoryless) or
    G(s, m) per next mode (coherent, see core.advisor). Shape grid shape + (n_outputs,) for a
    2-D model; (n_tau,) + grid shape + (n_outputs,) for an altitude-aware one, one layer per
    tau in grid_config.tau_layers_s, read by linear interpolation in tau."""

    grid_config: TableGridConfig
    model_config: EncounterModelConfig
    stored: np.ndarray
    """The values as stored: float32 Q-values, or uint16 codes (QuantizedCodes) of a quantized
    file, dequantized only where a lookup reads them (a fast-traffic table is 72 million
    values: read as codes it loads in a second and holds half the memory)."""
    metadata: dict

    @property
    def q_values(self) -> np.ndarray:
        """Every value, float32 (dequantized on each call for a quantized table)."""
        if isinstance(self.stored, QuantizedCodes):
            return self.stored.values(self.stored.codes)
        return self.stored

    def __post_init__(self) -> None:
        self.grid = self.grid_config.grid(self.model_config)
        try:
            self.output_space = output_space_from_metadata(self.metadata.get("outputs"), "score table")
        except ValueError as exc:
            raise TableFileError(str(exc)) from exc
        n_out = self.output_space.n_outputs
        self.tau_layers_s = np.asarray(self.grid_config.tau_layers_s(self.model_config), dtype=np.float64)
        layers = (len(self.tau_layers_s),) if self.model_config.vertical else ()
        expected = layers + self.grid.shape + (n_out,)
        array = self.stored.codes if isinstance(self.stored, QuantizedCodes) else self.stored
        if tuple(array.shape) != expected:
            raise TableFileError(f"score table has shape {tuple(array.shape)}, its grid, tau layers and "
                                 f"{self.output_space.kind} outputs need {expected}")
        shape = (len(self.tau_layers_s), self.grid.size, n_out)
        if isinstance(self.stored, QuantizedCodes):
            self._flat = np.ascontiguousarray(array.reshape(shape))
            self._read = self.stored.values
        else:
            self._flat = np.ascontiguousarray(array.reshape(shape), dtype=np.float32)
            self._read = None

    def _gather(self, layers, index) -> np.ndarray:
        values = self._flat[layers, index]
        return values if self._read is None else self._read(values)

    @property
    def n_values(self) -> int:
        return int(self._flat.size)

    @property
    def nbytes(self) -> int:
        """Memory of the values as held for lookup (uint16 codes or float32)."""
        return int(self._flat.nbytes)

    def lookup(self, states: np.ndarray, tau_s=None) -> np.ndarray:
        """Interpolated values (N, n_outputs) of MDP states (N, 5) and, for a 3-D table, tau
        (N,) or a scalar (s; None: 0, co-altitude), linear between the two nearest layers."""
        index, weight = self.grid.weights(states_to_grid_points(states))
        if len(self.tau_layers_s) == 1:
            return (self._gather(0, index) * weight[..., None]).sum(axis=1).astype(np.float64)
        tau = policy_tau_s(0.0 if tau_s is None else tau_s, float(self.tau_layers_s[-1]))
        tau = np.broadcast_to(tau, index.shape[:1])
        step = self.tau_layers_s[1] - self.tau_layers_s[0]
        lower = np.minimum((tau / step).astype(np.int64), len(self.tau_layers_s) - 2)
        frac = (tau - self.tau_layers_s[lower]) / step
        both = self._gather(np.stack((lower, lower + 1))[:, :, None], index[None])  # (2, M, 2^D, n_out)
        lo, hi = (both * weight[None, ..., None]).sum(axis=2)
        return (lo + frac[:, None] * (hi - lo)).astype(np.float64)


def table_metadata(grid_config: TableGridConfig, model_config: EncounterModelConfig, **extra: Any) -> dict:
    meta = layout_metadata(TABLE_FORMAT_NAME, TABLE_FORMAT_VERSION, model_config)
    meta["grid_axes"] = list(GRID_AXIS_NAMES)
    meta["grid"] = {k: (int(v) if k.startswith("n_") else [float(x) for x in v] if isinstance(v, tuple) else float(v))
                    for k, v in vars(grid_config).items()}
    meta["tau_layers_s"] = grid_config.tau_layers_s(model_config)
    meta.update(extra)
    return meta


COMPRESS_UP_TO_BYTES = 16 * 2**20
"""Tables up to this size are stored compressed (the tracked paper table: 6.7 MB, 2.9 MB on
disk); larger ones, made on each machine and never tracked (the coherent table and the
envelope bands, 56-144 MB), are stored as they are: unzipping the fast band took 0.85 s of
every advisory node's start, reading it as stored takes 0.1 s."""


def save_table(path: str | os.PathLike, q_values: np.ndarray, grid_config: TableGridConfig,
               model_config: EncounterModelConfig, quantize: bool = True, **extra: Any) -> Path:
    """Write one .npz: the Q-values and a JSON metadata record, atomically; compressed up to
    COMPRESS_UP_TO_BYTES.

    quantize stores Q as uint16 codes on the table's own [min, max] (step about 2e-5 for
    the paper's reward), half the bytes of float32.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    q = np.asarray(q_values, dtype=np.float32)
    meta = table_metadata(grid_config, model_config, **extra)
    arrays: dict[str, np.ndarray] = {}
    if quantize:
        lo, hi = float(q.min()), float(q.max())
        scale = (hi - lo) / 65535.0 if hi > lo else 1.0
        arrays["q_codes"] = np.round((q - lo) / scale).astype(np.uint16)
        meta["storage"] = {"dtype": "uint16", "offset": lo, "scale": scale}
    else:
        arrays["q_values"] = q
        meta["storage"] = {"dtype": "float32"}
    arrays["metadata_json"] = np.frombuffer(json.dumps(meta).encode("utf-8"), dtype=np.uint8)
    tmp = path.with_name(path.name + ".tmp")
    write = np.savez_compressed if sum(a.nbytes for a in arrays.values()) <= COMPRESS_UP_TO_BYTES else np.savez
    with open(tmp, "wb") as fh:
        write(fh, **arrays)
    os.replace(tmp, path)
    return path


def table_file_metadata(path: str | os.PathLike) -> dict:
    """The metadata record of a score-table file alone (its values are not read)."""
    try:
        with np.load(path, allow_pickle=False) as data:
            return json.loads(data["metadata_json"].tobytes().decode("utf-8"))
    except (zipfile.BadZipFile, OSError, ValueError, KeyError, EOFError, UnicodeDecodeError) as exc:
        raise TableFileError(f"{path}: no readable score-table metadata ({exc})") from exc


def load_table(path: str | os.PathLike) -> ScoreTable:
    """Read and validate a score-table file (no pickle)."""
    path = Path(path)
    if not path.exists():
        from .policy import missing_table_hint  # policy loads tables through this module, lazily
        raise TableFileError(f"score-table file not found: {path}{missing_table_hint(path)}")
    if not path.is_file():
        raise TableFileError(f"score-table path is not a file: {path}")
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
    except (zipfile.BadZipFile, OSError, ValueError, EOFError, io.UnsupportedOperation) as exc:
        raise TableFileError(f"score-table file {path} ({path.stat().st_size} bytes) is truncated or not an "
                             f".npz file: {exc}") from exc
    source = str(path)
    if "metadata_json" not in arrays:
        raise TableFileError(f"{source} is not an {TABLE_FORMAT_NAME} file (no metadata record)")
    try:
        meta = json.loads(arrays["metadata_json"].tobytes().decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise TableFileError(f"{source}: unreadable metadata record: {exc}") from exc
    if not isinstance(meta, dict) or meta.get("format") != TABLE_FORMAT_NAME:
        raise TableFileError(f"{source} is not an {TABLE_FORMAT_NAME} file (no '{TABLE_FORMAT_NAME}' format tag)")
    if meta.get("format_version") != TABLE_FORMAT_VERSION:
        raise TableFileError(f"{source}: format version {meta.get('format_version')}, this code reads "
                             f"{TABLE_FORMAT_VERSION}")
    try:
        validate_layout(meta, source)
    except WeightsFileError as exc:
        raise TableFileError(str(exc)) from exc
    if meta.get("grid_axes") != list(GRID_AXIS_NAMES):
        raise TableFileError(f"{source}: grid axes {meta.get('grid_axes')} do not match this code's "
                             f"{list(GRID_AXIS_NAMES)}")
    try:
        grid_config = TableGridConfig(**meta["grid"])
    except (KeyError, TypeError, ValueError) as exc:
        raise TableFileError(f"{source}: bad grid record: {exc}") from exc
    storage = meta.get("storage", {})
    if storage.get("dtype") == "uint16" and "q_codes" in arrays and arrays["q_codes"].dtype == np.uint16:
        if not (np.isfinite(storage.get("offset", np.nan)) and np.isfinite(storage.get("scale", np.nan))):
            raise TableFileError(f"{source}: non-finite quantization {storage}")
        q = QuantizedCodes(arrays["q_codes"], float(storage["offset"]), float(storage["scale"]))
    elif storage.get("dtype") == "float32" and "q_values" in arrays:
        q = arrays["q_values"].astype(np.float32)
        if not np.all(np.isfinite(q)):
            raise TableFileError(f"{source}: the table holds non-finite Q-values")
    else:
        raise TableFileError(f"{source}: storage {storage} does not match the arrays {sorted(arrays)}")
    return ScoreTable(grid_config, EncounterModelConfig.from_dict(meta["model_config"]), q, meta)


class ScoreTablePolicy:
    """A score table used as a policy: interpolated values, same interface as QNetworkPolicy."""

    def __init__(self, table: ScoreTable, name: str = "table"):
        self.table = table
        self.model_config = table.model_config
        self.metadata = table.metadata
        self.output_space = table.output_space
        self.name = name

    @classmethod
    def from_file(cls, path: str | os.PathLike, name: str | None = None):
        return cls(load_table(path), name or Path(path).stem)

    @property
    def vertical(self) -> bool:
        return self.model_config.vertical

    def values(self, states: np.ndarray, tau_s=None) -> np.ndarray:
        return self.table.lookup(states, tau_s)
