"""Policies over the MDP state: the Q-network, the clear-of-conflict reference, and fusion
of pairwise Q-values for several intruders.

Every policy maps states (N, 5) in raw SI units to Q-values (N, 6) in the paper's action
order, highest best. `advise` turns Q-values into advisory codes and issues COC outside
the state space the policy was made for.
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import torch

from .actions import COC, NUM_ACTIONS, RANGE
from .checkpoint import WeightsFileError, load_weights, model_config_of
from .config import EncounterModelConfig
from .network import QNetwork

FUSION_MODES = ("max_sum", "max_min")

DEFAULT_COC_MARGIN = 0.08
"""Online cost in favour of clear-of-conflict used by the shipped advisory logic: an alert
is issued only when it beats COC by more than this many Q-value units. Like ACAS X's online
costs it trades a little risk for fewer nuisance alerts; 0 is the paper's greedy policy.
Chosen on a tuning encounter set (seed 999), reported on the evaluator's default sets."""


class QNetworkPolicy:
    """A trained Q-network used as a policy (CPU, float32, no autograd)."""

    def __init__(self, network: QNetwork, model_config: EncounterModelConfig, name: str = "dqn",
                 metadata: dict | None = None, coc_margin: float = 0.0):
        self.coc_margin = float(coc_margin)
        self.network = network.eval()
        self.model_config = model_config
        self.name = name
        self.metadata = metadata or {}

    @classmethod
    def from_file(cls, path: str | os.PathLike, name: str | None = None, coc_margin: float = 0.0) -> "QNetworkPolicy":
        network, meta = load_weights(path)
        return cls(network, model_config_of(meta), name or Path(path).stem, meta, coc_margin)

    def q_values(self, states: np.ndarray) -> np.ndarray:
        with torch.inference_mode():
            x = torch.as_tensor(np.asarray(states, dtype=np.float32).reshape(-1, 5))
            return self.network(x).numpy().astype(np.float64)


class CocPolicy:
    """Unequipped reference: clear-of-conflict throughout."""

    name = "COC"
    coc_margin = 0.0

    def __init__(self, model_config: EncounterModelConfig | None = None):
        self.model_config = model_config or EncounterModelConfig()

    def q_values(self, states: np.ndarray) -> np.ndarray:
        q = np.zeros((np.asarray(states).reshape(-1, 5).shape[0], NUM_ACTIONS))
        q[:, COC] = 1.0
        return q


def advise(q_values: np.ndarray, states: np.ndarray, range_max_m: float, coc_margin: float = 0.0) -> np.ndarray:
    """Greedy advisory codes (COC favoured by coc_margin); COC where the intruder is beyond
    the modelled range or the state is not finite."""
    actions = np.argmax(_with_margin(q_values, coc_margin), axis=-1)
    outside = ~(np.asarray(states)[..., RANGE] <= range_max_m)
    return np.where(outside, COC, actions)


def fuse_q_values(pairwise_q: np.ndarray, mode: str) -> np.ndarray:
    """Fuse Q-values of pairwise encounters (n_intruders, 6) into one row (6,).

    max_sum: utilities add, the advisory maximizes their sum (Ong and Kochenderfer).
    max_min: the advisory maximizes the worst pairwise utility.
    """
    pairwise_q = np.asarray(pairwise_q, dtype=np.float64).reshape(-1, NUM_ACTIONS)
    if mode == "max_sum":
        return pairwise_q.sum(axis=0)
    if mode == "max_min":
        return pairwise_q.min(axis=0)
    raise ValueError(f"unknown fusion mode {mode!r}; expected one of {FUSION_MODES}")


SHIPPED_WEIGHTS_NAME = "acas_dqn_fast.pt"


def default_weights_path() -> Path:
    """The shipped weights, trained by `acas-train --config config/train/fast.yaml`."""
    return Path(__file__).resolve().parent.parent / "weights" / SHIPPED_WEIGHTS_NAME


def _with_margin(q_values: np.ndarray, coc_margin: float) -> np.ndarray:
    if coc_margin == 0.0:
        return q_values
    q = np.array(q_values, dtype=np.float64, copy=True)
    q[..., COC] += coc_margin
    return q


def fused_advisory(pairwise_q: np.ndarray, states: np.ndarray, range_max_m: float, mode: str,
                   coc_margin: float = 0.0):
    """One advisory against several intruders: fuse the Q-values of those inside the
    modelled range (an intruder beyond it is no threat and outside the policy's domain).

    Returns (code, fused_q); fused_q is None when no intruder is inside the range (COC).
    """
    states = np.asarray(states).reshape(-1, 5)
    inside = states[:, RANGE] <= range_max_m
    if not inside.any():
        return COC, None
    fused = fuse_q_values(np.asarray(pairwise_q).reshape(-1, NUM_ACTIONS)[inside], mode)
    return int(np.argmax(_with_margin(fused, coc_margin))), fused


POLICY_TYPES = ("dqn", "table")
SHIPPED_TABLE_NAME = "score_table_default.npz"


def default_table_path() -> Path:
    """The shipped score table, solved by `acas-solve-table --config config/table/default.yaml`."""
    return Path(__file__).resolve().parent.parent / "weights" / SHIPPED_TABLE_NAME


def policy_type_of(path: str | os.PathLike) -> str:
    """'table' for a score-table file (.npz), 'dqn' for network weights (anything else)."""
    return "table" if Path(path).suffix == ".npz" else "dqn"


def load_policy_file(path: str | os.PathLike, policy_type: str | None = None, name: str | None = None,
                     coc_margin: float = 0.0):
    """A DQN weights file or a score-table file as a policy; raises WeightsFileError
    (TableFileError for tables) with what is wrong, a file of the other kind included."""
    kind = policy_type_of(path)
    if policy_type is not None and policy_type in POLICY_TYPES and policy_type != kind:
        what = ".npz score table" if kind == "table" else "weights"
        raise WeightsFileError(f"{path}: the file looks like a {kind} policy file ({what}) "
                               f"but policy_type is {policy_type!r}")
    policy_type = policy_type or kind
    if policy_type == "dqn":
        return QNetworkPolicy.from_file(path, name=name, coc_margin=coc_margin)
    if policy_type == "table":
        from .table import ScoreTablePolicy
        return ScoreTablePolicy.from_file(path, name=name, coc_margin=coc_margin)
    raise ValueError(f"unknown policy type {policy_type!r}; expected one of {POLICY_TYPES}")
