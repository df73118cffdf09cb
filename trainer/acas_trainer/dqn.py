"""Q and G of section IV: the networks with their train step, and the sample generator."""
from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as F
from acas_dqn_ros.core.actions import NUM_ACTIONS, RANGE
from acas_dqn_ros.core.advisor import INITIAL_MODE, NEXT_MODE, NUM_MODES, output_space
from acas_dqn_ros.core.model import EncounterModel
from acas_dqn_ros.core.network import QNetwork

from .config import TrainConfig


def epsilon_at(sample_count: int, config: TrainConfig) -> float:
    """Linear annealing from epsilon_start to epsilon_final over epsilon_decay_samples."""
    frac = np.clip(np.asarray(sample_count, dtype=np.float64) / max(config.epsilon_decay_samples, 1), 0.0, 1.0)
    return config.epsilon_start + frac * (config.epsilon_final - config.epsilon_start)


class QLearner:
    """Q: online and target networks, epsilon-greedy action choice, the train step.

    The networks output G(s, j) for the policy's output space (core.advisor): one value per
    advisory (memoryless, the paper) or per next mode (coherent). A sample trains the output
    j = column[mode, action] it took, towards the expected r + gamma * max_a' Q(s', j, a')
    with Q(s', j, a') = R_c[j, a'] + G_target(s', column[j, a']) (for the memoryless space
    column[j] is the identity and R_c is 0: the paper's target)."""

    def __init__(self, config: TrainConfig, model: EncounterModel, device: torch.device):
        self.config = config
        self.device = device
        self.space = output_space(config.policy_kind, config.costs)
        n_out = self.space.n_outputs
        self.online, self.target = (
            QNetwork(config.hidden_sizes, model.input_mean, model.input_range, n_out, model.input_dim,
                     closest_approach=config.closest_approach_inputs).to(device) for _ in range(2))
        self.input_dim = model.input_dim
        self._column = torch.as_tensor(self.space.column, device=device)
        self._coherence = torch.as_tensor(self.space.rewards, dtype=torch.float32, device=device)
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

    def act(self, states: np.ndarray, modes: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """GETACTION for a batch of states in their modes; counts each state as one sample."""
        n = len(states)
        first = self.samples
        self.samples += n
        counts = first + 1 + np.arange(n)
        random_actions = rng.integers(0, NUM_ACTIONS, size=n)
        if counts[-1] <= self.config.replay_initial_samples:
            return random_actions
        explore = (rng.random(n) < epsilon_at(counts, self.config)) | (counts <= self.config.replay_initial_samples)
        with torch.no_grad():
            g = self.online(torch.as_tensor(states, dtype=torch.float32, device=self.device)).cpu().numpy()
        greedy = self.space.q_from_values(g, modes).argmax(axis=1)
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
            g_next = self.target(s_next.reshape(batch * k, self.input_dim)).reshape(batch, k, -1)
            columns = self._column[a].unsqueeze(1).expand(batch, k, NUM_ACTIONS)  # output j is the next mode
            q_next = torch.gather(g_next, 2, columns) + self._coherence[a].unsqueeze(1)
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
    an intruder past range_max_m restarts that trajectory from a random state. For the
    coherent model each trajectory also carries its advisory mode; a restart draws a random
    mode, so every mode is explored.
    """

    def __init__(self, model: EncounterModel, n_trajectories: int, n_successors: int,
                 rng: np.random.Generator, coherent: bool = False):
        self.model = model
        self.n_successors = n_successors
        self.coherent = coherent
        self.states = model.random_inputs(n_trajectories, rng)
        self.modes = self._random_modes(n_trajectories, rng)

    def _random_modes(self, n: int, rng: np.random.Generator) -> np.ndarray:
        if not self.coherent:
            return np.full(n, INITIAL_MODE, dtype=np.int64)
        return rng.integers(0, NUM_MODES, size=n)

    def generate(self, learner: QLearner, rng: np.random.Generator, random_actions: bool = False):
        """One new sample per trajectory (state, output index trained, rewards, successors,
        terminal); random_actions refills memory without counting."""
        states, modes = self.states, self.modes
        if random_actions:
            actions = rng.integers(0, NUM_ACTIONS, size=len(states))
        else:
            actions = learner.act(states, modes, rng)
        outputs = learner.space.column[modes, actions]
        nxt, rewards, terminal = self.model.sample_input_successors(states, actions, self.n_successors, rng)
        follow = nxt[:, 0, :].copy()
        next_modes = NEXT_MODE[modes, actions] if self.coherent else modes.copy()
        restart = follow[:, RANGE] > self.model.config.range_max_m
        if restart.any():
            follow[restart] = self.model.random_inputs(int(restart.sum()), rng)
            next_modes[restart] = self._random_modes(int(restart.sum()), rng)
        self.states, self.modes = follow, next_modes
        return (states.astype(np.float32), outputs, rewards.astype(np.float32),
                nxt.astype(np.float32), terminal)
