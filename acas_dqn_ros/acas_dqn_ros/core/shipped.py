"""The shipped policies by name: variants, policy types, envelope bands and their files.
Free of torch, so a tool that only names a policy (acas-sim's flags, the node's parameter
choices) starts without importing it (2 s here)."""
from __future__ import annotations

from pathlib import Path


POLICY_VARIANTS = {"coherent": "coherent", "paper": "memoryless"}
"""Shipped variants and the output-space kind each one has: coherent (the default: the mode
is part of the state) and paper (the paper's MDP, whose policy has no memory: the kind the
policy files record is "memoryless"). Files, presets, flags and result folders are named by
the variant: acas_dqn_<variant>.pt, score_table_<variant>.npz, config/train/<variant>.yaml."""
SHIPPED_WEIGHTS = {variant: f"acas_dqn_{variant}.pt" for variant in POLICY_VARIANTS}
ENVELOPE_BANDS = {"coherent": ("coherent_slow", "coherent_fast")}
"""The band tables that widen a variant's envelope (issue 26): each answers the intruders of its
speed band beside the variant's own policy (BandedPolicy): slow (0-10 m/s) and fast (20-80 m/s)
traffic around the coherent policy's 10-20 m/s."""
SHIPPED_TABLES = {name: f"score_table_{name}.npz"
                  for name in list(POLICY_VARIANTS) + [b for bands in ENVELOPE_BANDS.values() for b in bands]}
"""Score-table files by name: each variant's, and each envelope band's."""


def _weights_dir() -> Path:
    return Path(__file__).resolve().parent.parent / "weights"


def default_weights_path(variant: str = "coherent") -> Path:
    """The shipped network of a variant (config/train/coherent.yaml or config/train/paper.yaml)."""
    return _weights_dir() / SHIPPED_WEIGHTS[variant]


POLICY_TYPES = ("dqn", "table")


def default_table_path(variant: str = "coherent") -> Path:
    """The shipped score table of a variant (config/table/coherent.yaml or config/table/paper.yaml)."""
    return _weights_dir() / SHIPPED_TABLES[variant]
