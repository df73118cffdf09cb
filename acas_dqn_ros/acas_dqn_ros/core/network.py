"""The Q-network: a fully connected ReLU network with the state normalization inside.

It takes raw SI states in the order of `actions.STATE_NAMES` and returns one value per
output: a Q-value per action in the paper's order (memoryless, 6 outputs), or the value
G(s, m) of each next mode (coherent, 10 outputs; see `core.advisor`). Keeping the normalization in the module means the weights
file, the ONNX graph and every caller agree on it by construction.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np
import torch
from torch import nn

from .actions import NUM_ACTIONS, STATE_DIM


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


class QNetwork(nn.Module):
    def __init__(self, hidden_sizes: Sequence[int], state_mean: Sequence[float],
                 state_range: Sequence[float], n_outputs: int = NUM_ACTIONS, input_dim: int = STATE_DIM):
        super().__init__()
        self.n_outputs = int(n_outputs)
        # the five horizontal inputs, then tau_s for an altitude-aware (3-D) policy
        self.input_dim = int(input_dim)
        self.hidden_sizes = tuple(int(h) for h in hidden_sizes)
        if not self.hidden_sizes or min(self.hidden_sizes) < 1:
            raise ValueError(f"hidden_sizes must be a non-empty list of positive ints, got {hidden_sizes}")
        self.register_buffer("state_mean", torch.as_tensor(state_mean, dtype=torch.float32).reshape(self.input_dim))
        self.register_buffer("state_range", torch.as_tensor(state_range, dtype=torch.float32).reshape(self.input_dim))
        layers: list[nn.Module] = []
        width = self.input_dim
        for h in self.hidden_sizes:
            layers += [nn.Linear(width, h), nn.ReLU()]
            width = h
        layers.append(nn.Linear(width, self.n_outputs))
        self.layers = nn.Sequential(*layers)

    def forward(self, state: torch.Tensor) -> torch.Tensor:
        return self.layers(normalize_states(state, self.state_mean, self.state_range))

    def linear_layers(self) -> list[nn.Linear]:
        return [m for m in self.layers if isinstance(m, nn.Linear)]

    def num_parameters(self) -> int:
        return sum(p.numel() for p in self.parameters())
