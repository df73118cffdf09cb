"""Policies over the MDP state: the network, the clear-of-conflict reference, the shipped files.

Every policy maps states (N, 5) in raw SI units to its outputs (`values`), described by its
`output_space`; the decision rule (modes, costs, margin, fusion, range gate) is
`core.advisor.Advisor`, the one every caller uses.
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import torch

from .actions import COC, NUM_ACTIONS, STATE_DIM
from .advisor import OutputSpace, output_space, output_space_from_metadata
from .weights_file import WeightsFileError, load_weights, model_config_of
from .config import EncounterModelConfig
from .network import QNetwork, normalize_states, relu_mlp_forward
from .vertical import policy_tau_s


class QNetworkPolicy:
    """A trained network used as a policy (CPU, float32, no autograd).

    `values(states)` are its outputs G(s, .): one per advisory (memoryless, the paper) or one
    per next mode (coherent); `core.advisor.Advisor` turns them into advisories."""

    def __init__(self, network: QNetwork, model_config: EncounterModelConfig, name: str = "dqn",
                 metadata: dict | None = None, space: OutputSpace | None = None):
        self.network = network.eval()
        self._numpy_layers = None
        self.model_config = model_config
        self.name = name
        self.metadata = metadata or {}
        self.output_space = space or output_space("memoryless")
        if self.output_space.n_outputs != network.n_outputs:
            raise WeightsFileError(f"{name}: network has {network.n_outputs} outputs, a {self.output_space.kind} "
                                   f"policy needs {self.output_space.n_outputs}")

    @classmethod
    def from_file(cls, path: str | os.PathLike, name: str | None = None) -> "QNetworkPolicy":
        network, meta = load_weights(path)
        try:
            space = output_space_from_metadata(meta.get("outputs"), str(path))
        except ValueError as exc:
            raise WeightsFileError(str(exc)) from exc
        return cls(network, model_config_of(meta), name or Path(path).stem, meta, space)

    @property
    def vertical(self) -> bool:
        """An altitude-aware policy: tau_s is its sixth input."""
        return self.model_config.vertical

    def values(self, states: np.ndarray, tau_s=None) -> np.ndarray:
        """Outputs (N, n_outputs) of horizontal states (N, 5), and of tau (N,) or a scalar (s)
        for a 3-D policy (None: co-altitude, tau 0); a 2-D policy ignores tau."""
        x = np.asarray(states, dtype=np.float32).reshape(-1, STATE_DIM)
        if self.network.input_dim > STATE_DIM:
            tau = policy_tau_s(0.0 if tau_s is None else tau_s, self.model_config.tau_max_s)
            x = np.concatenate([x, np.broadcast_to(tau, x.shape[:1]).astype(np.float32)[:, None]], axis=1)
        if x.shape[0] <= SMALL_BATCH:
            return self._small_batch_values(x)
        with torch.inference_mode():
            return self.network(torch.as_tensor(x)).numpy().astype(np.float64)

    def _small_batch_values(self, x: np.ndarray) -> np.ndarray:
        """The network's forward pass in numpy (`network.relu_mlp_forward`, the pass the exports
        and the verifier use), for the few states of an advisory cycle: torch's per-operator
        dispatch costs more than the arithmetic there (20 states: 0.13 ms here against 0.35 ms). The
        same values as the torch pass to float32 rounding (tested). The weights are read once."""
        if self._numpy_layers is None:
            with torch.no_grad():
                layers = self.network.linear_layers()
                self._numpy_layers = ([m.weight.double().numpy() for m in layers],
                                      [m.bias.double().numpy() for m in layers],
                                      self.network.state_mean.double().numpy(),
                                      self.network.state_range.double().numpy())
        weights, biases, mean, scale = self._numpy_layers
        return relu_mlp_forward(weights, biases, normalize_states(np.asarray(x, dtype=np.float64), mean, scale))


class CocPolicy:
    """Unequipped reference: clear-of-conflict throughout."""

    name = "COC"

    def __init__(self, model_config: EncounterModelConfig | None = None):
        self.model_config = model_config or EncounterModelConfig()
        self.output_space = output_space("memoryless")

    vertical = False

    def values(self, states: np.ndarray, tau_s=None) -> np.ndarray:
        q = np.zeros((np.asarray(states).reshape(-1, STATE_DIM).shape[0], NUM_ACTIONS))
        q[:, COC] = 1.0
        return q


SMALL_BATCH = 256
"""Up to this many states a QNetworkPolicy evaluates in numpy (an advisory cycle), beyond in torch."""

POLICY_VARIANTS = {"coherent": "coherent", "paper": "memoryless"}
"""Shipped variants and the output-space kind each one has: coherent (the default: the mode
is part of the state) and paper (the paper's MDP, whose policy has no memory: the kind the
policy files record is "memoryless"). Files, presets, flags and result folders are named by
the variant: acas_dqn_<variant>.pt, score_table_<variant>.npz, config/train/<variant>.yaml."""
SHIPPED_WEIGHTS = {variant: f"acas_dqn_{variant}.pt" for variant in POLICY_VARIANTS}
SHIPPED_TABLES = {variant: f"score_table_{variant}.npz" for variant in POLICY_VARIANTS}


def _weights_dir() -> Path:
    return Path(__file__).resolve().parent.parent / "weights"


def default_weights_path(variant: str = "coherent") -> Path:
    """The shipped network of a variant (config/train/coherent.yaml or config/train/paper.yaml)."""
    return _weights_dir() / SHIPPED_WEIGHTS[variant]


POLICY_TYPES = ("dqn", "table")


def default_table_path(variant: str = "coherent") -> Path:
    """The shipped score table of a variant (config/table/coherent.yaml or config/table/paper.yaml)."""
    return _weights_dir() / SHIPPED_TABLES[variant]


TABLES_MADE_ON_DEMAND = {"coherent": "config/table/coherent.yaml"}
"""Score tables not in the repository (the coherent one is 26 MB, and a re-made one would
add as much to the history each time): `./setup.sh` makes them (about 90 s here), or the
command of table_make_command. The paper's table (3 MB) is tracked."""


def table_make_command(variant: str = "coherent") -> str:
    """The command, run in the repository, that solves a variant's table and puts it where
    default_table_path looks (the installed package and the repository's weights folder)."""
    return (f"acas-solve-table --config {TABLES_MADE_ON_DEMAND.get(variant, f'config/table/{variant}.yaml')} "
            f"--out runs/table_{variant} --ship {variant}")


def missing_table_hint(path: str | os.PathLike) -> str:
    """What to tell a user whose table file is missing: for a variant's table made on
    demand, the command that makes it; else nothing."""
    name = Path(path).name
    for variant, file_name in SHIPPED_TABLES.items():
        if name == file_name and variant in TABLES_MADE_ON_DEMAND:
            return (f"; the {variant} score table is made on demand, not shipped in the repository: run "
                    f"`{table_make_command(variant)}` in the repository (about 90 s; ./setup.sh does it)")
    return ""


def default_policy_path(policy_type: str = "dqn", variant: str = "coherent") -> Path:
    if variant not in POLICY_VARIANTS:
        raise ValueError(f"unknown policy variant {variant!r}; expected one of {tuple(POLICY_VARIANTS)}")
    return default_table_path(variant) if policy_type == "table" else default_weights_path(variant)


def policy_type_of(path: str | os.PathLike) -> str:
    """'table' for a score-table file (.npz), 'dqn' for network weights (anything else)."""
    return "table" if Path(path).suffix == ".npz" else "dqn"


def load_policy_file(path: str | os.PathLike, policy_type: str | None = None, name: str | None = None):
    """A DQN weights file or a score-table file as a policy; raises WeightsFileError
    (TableFileError for tables) with what is wrong, a file of the other kind included."""
    kind = policy_type_of(path)
    if policy_type is not None and policy_type in POLICY_TYPES and policy_type != kind:
        what = ".npz score table" if kind == "table" else "weights"
        raise WeightsFileError(f"{path}: the file looks like a {kind} policy file ({what}) "
                               f"but policy_type is {policy_type!r}")
    policy_type = policy_type or kind
    if policy_type == "dqn":
        return QNetworkPolicy.from_file(path, name=name)
    if policy_type == "table":
        from .table import ScoreTablePolicy
        return ScoreTablePolicy.from_file(path, name=name)
    raise ValueError(f"unknown policy type {policy_type!r}; expected one of {POLICY_TYPES}")
