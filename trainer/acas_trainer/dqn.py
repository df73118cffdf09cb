"""Q and G of section IV: the networks with their train step, and the sample generator."""
from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as F

from acas_dqn_ros.core.actions import NUM_ACTIONS, RANGE, STATE_DIM
from acas_dqn_ros.core.model import EncounterModel
from acas_dqn_ros.core.network import QNetwork

from .config import TrainConfig


def epsilon_at(sample_count: int, config: TrainConfig) -> float:
    """Linear annealing from epsilon_start to epsilon_final over epsilon_decay_samples."""
    frac = np.clip(np.asarray(sample_count, dtype=np.float64) / max(config.epsilon_decay_samples, 1), 0.0, 1.0)
    return config.epsilon_start + frac * (config.epsilon_final - config.epsilon_start)


class QLearner:
    """Q: online and target networks, epsilon-greedy action choice, the train step."""

    def __init__(self, config: TrainConfig, model: EncounterModel, device: torch.device):
        self.config = config
        self.device = device
        self.online = QNetwork(config.hidden_sizes, model.state_mean, model.state_range).to(device)
        self.target = QNetwork(config.hidden_sizes, model.state_mean, model.state_range).to(device)
        self.target.load_state_dict(self.online.state_dict())
        self.target.requires_grad_(False)
        params = self.online.parameters()
        if config.optimizer == "adamax":
            self.optimizer = torch.optim.Adamax(params, lr=config.learning_rate)
        elif config.optimizer == "adam":
            self.optimizer = torch.optim.Adam(params, lr=config.learning_rate)
        else:
            self.optimizer = torch.optim.SGD(params, lr=config.learning_rate)
        self.updates = 0
        self.samples = 0  # Algorithm 2's count: actions generated so far

    def act(self, states: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """GETACTION for a batch of states; counts each state as one generated sample."""
        n = len(states)
        first = self.samples
        self.samples += n
        counts = first + 1 + np.arange(n)
        random_actions = rng.integers(0, NUM_ACTIONS, size=n)
        if counts[-1] <= self.config.replay_initial_samples:
            return random_actions
        explore = (rng.random(n) < epsilon_at(counts, self.config)) | (counts <= self.config.replay_initial_samples)
        with torch.no_grad():
            q = self.online(torch.as_tensor(states, dtype=torch.float32, device=self.device))
        greedy = q.argmax(dim=1).cpu().numpy()
        return np.where(explore, random_actions, greedy)

    def train_step(self, states, actions, rewards, next_states, terminal) -> dict:
        """One gradient step on the expected loss (10) of a batch."""
        cfg = self.config
        dev = self.device
        s = torch.as_tensor(states, device=dev)
        a = torch.as_tensor(actions, device=dev)
        r = torch.as_tensor(rewards, device=dev)
        s_next = torch.as_tensor(next_states, device=dev)
        done = torch.as_tensor(terminal, device=dev)
        with torch.no_grad():
            batch, k = r.shape
            q_next = self.target(s_next.reshape(batch * k, STATE_DIM)).reshape(batch, k, NUM_ACTIONS)
            bootstrap = q_next.max(dim=2).values.masked_fill(done, 0.0)
            target = (r + cfg.gamma * bootstrap).mean(dim=1)
        q = self.online(s).gather(1, a.unsqueeze(1)).squeeze(1)
        if cfg.loss == "mse":
            loss = F.mse_loss(q, target)
        else:
            loss = F.smooth_l1_loss(q, target)
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        if cfg.max_grad_norm > 0:
            torch.nn.utils.clip_grad_norm_(self.online.parameters(), cfg.max_grad_norm)
        self.optimizer.step()
        self.updates += 1
        if self.updates % cfg.target_update_every == 0:
            self.target.load_state_dict(self.online.state_dict())
        return {"loss": loss.detach(), "q_mean": q.detach().mean(), "target_mean": target.mean()}

    def state_dict(self) -> dict:
        return {"online": self.online.state_dict(), "target": self.target.state_dict(),
                "optimizer": self.optimizer.state_dict(), "updates": self.updates, "samples": self.samples}

    def load_state_dict(self, state: dict) -> None:
        self.online.load_state_dict(state["online"])
        self.target.load_state_dict(state["target"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.updates = int(state["updates"])
        self.samples = int(state["samples"])


class SampleGenerator:
    """G: parallel trajectories through the encounter model.

    Each trajectory advances along its first sampled successor (Algorithm 1, line 12);
    an intruder past range_max_m restarts that trajectory from a random state.
    """

    def __init__(self, model: EncounterModel, n_trajectories: int, n_successors: int,
                 rng: np.random.Generator):
        self.model = model
        self.n_successors = n_successors
        self.states = model.random_states(n_trajectories, rng)

    def generate(self, learner: QLearner, rng: np.random.Generator, random_actions: bool = False):
        """One new sample per trajectory; random_actions refills memory without counting."""
        states = self.states
        if random_actions:
            actions = rng.integers(0, NUM_ACTIONS, size=len(states))
        else:
            actions = learner.act(states, rng)
        nxt, rewards, terminal = self.model.sample_successors(states, actions, self.n_successors, rng)
        follow = nxt[:, 0, :].copy()
        restart = follow[:, RANGE] > self.model.config.range_max_m
        if restart.any():
            follow[restart] = self.model.random_states(int(restart.sum()), rng)
        self.states = follow
        return (states.astype(np.float32), actions, rewards.astype(np.float32),
                nxt.astype(np.float32), terminal)
