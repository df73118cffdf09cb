"""The self-describing weights file: save, load with weights_only=True, and validate.

A weights file carries everything needed to use it without the code that made it:
architecture, normalization, state layout, action order, the encounter model (dt among
it), the training config and seed, and the code version. Loading checks each of those
against this code and says exactly what does not match.
"""
from __future__ import annotations

import os
import pickle
import zipfile
from pathlib import Path
from typing import Any

import torch

from .actions import ACTION_BANK_DEG, ACTION_NAMES, NUM_ACTIONS, STATE_DIM, STATE_NAMES, STATE_UNITS, action_table
from .config import EncounterModelConfig
from .network import CLOSEST_APPROACH_INPUTS, MIRROR_FOLDS, PERIODIC_INPUT_NAMES, QNetwork

FORMAT_NAME = "acas-dqn-weights"
FORMAT_VERSION = 1


class WeightsFileError(ValueError):
    """A weights file that is missing, unreadable, or does not match this code."""


def policy_input_names(model_config: EncounterModelConfig) -> list[str]:
    """The inputs of a policy on this model: the five horizontal states, then tau_s (s) when the
    model is altitude-aware (core.vertical)."""
    from .vertical import TAU_INPUT_NAME

    return list(STATE_NAMES) + ([TAU_INPUT_NAME] if model_config.vertical else [])


def layout_metadata(format_name: str, format_version: int, model_config: EncounterModelConfig) -> dict:
    """What every policy file records about itself: format, state layout, action order, model."""
    return {
        "format": format_name,
        "format_version": format_version,
        "state_names": list(STATE_NAMES),
        "state_units": list(STATE_UNITS),
        "actions": action_table(),
        "dt_s": float(model_config.dt_s),
        "model_config": model_config.to_dict(),
        "vertical": {"tau_max_s": float(model_config.tau_max_s),
                     "vertical_threshold_m": float(model_config.vertical_threshold_m)} if model_config.vertical else None,
    }


def weights_metadata(network: QNetwork, model_config: EncounterModelConfig, **extra: Any) -> dict:
    meta = layout_metadata(FORMAT_NAME, FORMAT_VERSION, model_config)
    meta.update({
        "architecture": {"type": "mlp_relu", "hidden_sizes": list(network.hidden_sizes),
                         "n_outputs": int(network.n_outputs), "input_dim": int(network.input_dim),
                         "input_names": policy_input_names(model_config),
                         "periodic_inputs": [policy_input_names(model_config)[i] for i in network.periodic_inputs],
                         "n_kinds": int(network.n_kinds), "kind_prior": network.kind_prior,
                         "closest_approach_inputs": [dict(spec) for spec in CLOSEST_APPROACH_INPUTS]
                         if network.closest_approach else [],
                         "mirror_fold": None if network.mirror_fold is None else {
                             "by": network.mirror_fold, "output_mirror": list(network.output_mirror)}},
        "normalization": {
            "mean": [float(v) for v in network.state_mean],
            "range": [float(v) for v in network.state_range],
        },
    })
    meta.update(extra)
    return meta


def save_weights(path: str | os.PathLike, network: QNetwork, model_config: EncounterModelConfig,
                 **extra: Any) -> Path:
    """Write the weights file atomically (temp file, then rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    payload = weights_metadata(network, model_config, **extra)
    payload["state_dict"] = {k: v.detach().cpu().clone() for k, v in network.state_dict().items()}
    tmp = path.with_name(path.name + ".tmp")
    torch.save(payload, tmp)
    os.replace(tmp, path)
    return path


def _read(path: Path) -> dict:
    if not path.exists():
        raise WeightsFileError(f"weights file not found: {path}")
    if not path.is_file():
        raise WeightsFileError(f"weights path is not a file: {path}")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except (RuntimeError, EOFError, zipfile.BadZipFile, pickle.UnpicklingError, OSError, ValueError) as exc:
        size = path.stat().st_size
        raise WeightsFileError(
            f"weights file {path} ({size} bytes) is truncated or not a torch weights file: {exc}") from exc
    if not isinstance(payload, dict) or payload.get("format") != FORMAT_NAME:
        raise WeightsFileError(f"{path} is not an {FORMAT_NAME} file (no '{FORMAT_NAME}' format tag)")
    return payload


def validate_metadata(payload: dict, source: str = "weights file") -> None:
    """Raise WeightsFileError unless the file's layout matches this code."""
    version = payload.get("format_version")
    if version != FORMAT_VERSION:
        raise WeightsFileError(f"{source}: format version {version}, this code reads {FORMAT_VERSION}")
    validate_layout(payload, source)
    arch = payload.get("architecture", {})
    if arch.get("type") != "mlp_relu":
        raise WeightsFileError(f"{source}: unknown architecture {arch.get('type')!r}")


def validate_layout(payload: dict, source: str) -> None:
    """Action order, state layout and encounter model of any policy file (weights or table)."""
    names = [a.get("name") for a in payload.get("actions", [])]
    banks = [a.get("bank_deg") for a in payload.get("actions", [])]
    if names != list(ACTION_NAMES) or banks != list(ACTION_BANK_DEG):
        raise WeightsFileError(
            f"{source}: action order {names} (banks {banks}) does not match this code's "
            f"{list(ACTION_NAMES)} (banks {list(ACTION_BANK_DEG)})")
    if list(payload.get("state_names", [])) != list(STATE_NAMES):
        raise WeightsFileError(
            f"{source}: state layout {payload.get('state_names')} does not match this code's {list(STATE_NAMES)}")
    try:
        EncounterModelConfig.from_dict(payload.get("model_config", {}))
    except (TypeError, ValueError) as exc:
        raise WeightsFileError(f"{source}: bad model_config: {exc}") from exc


def load_weights(path: str | os.PathLike) -> tuple[QNetwork, dict]:
    """Load a weights file into a QNetwork in eval mode; returns (network, metadata)."""
    path = Path(path)
    payload = _read(path)
    validate_metadata(payload, str(path))
    meta = {k: v for k, v in payload.items() if k != "state_dict"}
    norm = payload["normalization"]
    try:
        arch = payload["architecture"]
        names = policy_input_names(model_config_of(payload))
        periodic = arch.get("periodic_inputs") or []
        unknown = [n for n in periodic if n not in PERIODIC_INPUT_NAMES or n not in names]
        if unknown:
            raise WeightsFileError(f"{path}: periodic inputs {unknown} are not angles this code encodes "
                                   f"({list(PERIODIC_INPUT_NAMES)})")
        derived = arch.get("closest_approach_inputs") or []
        if derived and [dict(d) for d in derived] != [dict(d) for d in CLOSEST_APPROACH_INPUTS]:
            raise WeightsFileError(f"{path}: closest-approach inputs {derived} differ from the ones this code "
                                   f"computes ({list(CLOSEST_APPROACH_INPUTS)})")
        fold = arch.get("mirror_fold")
        if fold is not None and (not isinstance(fold, dict) or fold.get("by") not in MIRROR_FOLDS):
            raise WeightsFileError(f"{path}: mirror fold {fold!r} is not one this code answers through "
                                   f"(by: one of {list(MIRROR_FOLDS)})")
        network = QNetwork(arch["hidden_sizes"], norm["mean"], norm["range"], int(arch.get("n_outputs", NUM_ACTIONS)),
                           int(arch.get("input_dim", STATE_DIM)), [names.index(n) for n in periodic],
                           int(arch.get("n_kinds", 1)), arch.get("kind_prior"), closest_approach=bool(derived),
                           mirror_fold=None if fold is None else fold["by"],
                           output_mirror=None if fold is None else fold.get("output_mirror"))
        network.load_state_dict(payload["state_dict"])
    except WeightsFileError:
        raise
    except (KeyError, RuntimeError, ValueError, TypeError) as exc:
        raise WeightsFileError(f"{path}: tensors do not fit the declared architecture: {exc}") from exc
    expected = len(policy_input_names(model_config_of(meta)))
    if network.input_dim != expected:
        raise WeightsFileError(f"{path}: the network takes {network.input_dim} inputs, its encounter model "
                               f"({'3-D, tau_max_s > 0' if expected > STATE_DIM else '2-D'}) needs {expected}")
    network.eval()
    return network, meta


def model_config_of(meta: dict) -> EncounterModelConfig:
    return EncounterModelConfig.from_dict(meta["model_config"])
