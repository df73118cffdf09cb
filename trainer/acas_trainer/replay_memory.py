"""D: the FIFO replay memory, preallocated numpy arrays of (s, a, r[K], s'[K], terminal[K])."""
from __future__ import annotations

from pathlib import Path

import numpy as np
from acas_dqn_ros.core.actions import STATE_DIM


class ReplayMemory:
    def __init__(self, capacity: int, n_successors: int, state_dim: int = STATE_DIM):
        self.capacity = int(capacity)
        self.n_successors = int(n_successors)
        self.states = np.zeros((capacity, state_dim), dtype=np.float32)
        self.actions = np.zeros(capacity, dtype=np.int64)
        self.rewards = np.zeros((capacity, n_successors), dtype=np.float32)
        self.next_states = np.zeros((capacity, n_successors, state_dim), dtype=np.float32)
        self.terminal = np.zeros((capacity, n_successors), dtype=bool)
        self.cursor = 0  # next slot to write
        self.size = 0

    def __len__(self) -> int:
        return self.size

    def store(self, states, actions, rewards, next_states, terminal) -> None:
        """Append a batch; when full, the oldest entries are overwritten first."""
        n = len(actions)
        if n > self.capacity:
            raise ValueError("batch larger than the replay capacity")
        idx = (self.cursor + np.arange(n)) % self.capacity
        self.states[idx] = states
        self.actions[idx] = actions
        self.rewards[idx] = rewards
        self.next_states[idx] = next_states
        self.terminal[idx] = terminal
        self.cursor = int((self.cursor + n) % self.capacity)
        self.size = int(min(self.size + n, self.capacity))

    def sample_indices(self, batch_size: int, rng: np.random.Generator) -> np.ndarray:
        return rng.integers(0, self.size, size=batch_size)

    def batch(self, idx: np.ndarray):
        return (self.states[idx], self.actions[idx], self.rewards[idx], self.next_states[idx],
                self.terminal[idx])

    def oldest_first(self) -> np.ndarray:
        """Indices of the stored entries from oldest to newest."""
        if self.size < self.capacity:
            return np.arange(self.size)
        return (self.cursor + np.arange(self.capacity)) % self.capacity

    def save(self, path: Path) -> None:
        """Save the filled slots as they lie, with the cursor, so a resumed run draws the
        very batches the uninterrupted run would have drawn."""
        n = self.size
        tmp = path.with_name(path.name + ".tmp.npz")
        np.savez(tmp, states=self.states[:n], actions=self.actions[:n], rewards=self.rewards[:n],
                 next_states=self.next_states[:n], terminal=self.terminal[:n], cursor=self.cursor)
        tmp.replace(path)

    def load(self, path: Path) -> None:
        with np.load(path) as data:
            n = len(data["actions"])
            if n > self.capacity or data["rewards"].shape[1] != self.n_successors:
                raise ValueError(f"{path}: replay memory does not fit capacity {self.capacity} "
                                 f"with {self.n_successors} successors")
            for name in ("states", "actions", "rewards", "next_states", "terminal"):
                getattr(self, name)[:n] = data[name]
            self.size = n
            self.cursor = int(data["cursor"])
