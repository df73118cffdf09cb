"""Epsilon schedule, replay memory, train step, determinism and kill-and-resume."""
import dataclasses
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch
from acas_dqn_ros.core.advisor import INITIAL_MODE, NUM_MODES, Advisor, mode_by_name
from acas_dqn_ros.core.weights_file import load_weights
from acas_dqn_ros.core.model import EncounterModel
from acas_trainer.config import TrainConfig
from acas_trainer.dqn import QLearner, epsilon_at
from acas_trainer.replay_memory import ReplayMemory
from acas_trainer.train import train


def test_epsilon_schedule():
    cfg = TrainConfig(epsilon_start=1.0, epsilon_final=0.1, epsilon_decay_samples=1000,
                      replay_initial_samples=512, batch_size=512)
    assert epsilon_at(0, cfg) == pytest.approx(1.0)
    assert epsilon_at(500, cfg) == pytest.approx(0.55)
    assert epsilon_at(1000, cfg) == pytest.approx(0.1)
    assert epsilon_at(10**9, cfg) == pytest.approx(0.1)


def test_actions_random_during_initial_fill_then_greedy():
    cfg = TrainConfig(replay_initial_samples=600, batch_size=512, epsilon_start=0.0, epsilon_final=0.0,
                      hidden_sizes=[8])
    model = EncounterModel()
    learner = QLearner(cfg, model, torch.device("cpu"))
    rng = np.random.default_rng(0)
    states = model.random_states(600, rng)
    modes = np.full(600, INITIAL_MODE)
    first = learner.act(states, modes, rng)
    assert len(np.unique(first)) == 6  # random phase
    again = learner.act(states, modes, rng)  # epsilon 0: purely greedy now
    with torch.no_grad():
        greedy = learner.online(torch.as_tensor(states, dtype=torch.float32)).argmax(1).numpy()
    np.testing.assert_array_equal(again, greedy)
    assert learner.samples == 1200


def test_replay_fifo_order_and_capacity():
    mem = ReplayMemory(capacity=5, n_successors=2)
    for i in range(7):
        mem.store(np.full((1, 5), i), np.array([i % 6]), np.full((1, 2), i), np.full((1, 2, 5), i),
                  np.zeros((1, 2), bool))
    assert len(mem) == 5
    order = mem.oldest_first()
    np.testing.assert_array_equal(mem.states[order, 0], [2, 3, 4, 5, 6])  # 0 and 1 went first
    idx = mem.sample_indices(1000, np.random.default_rng(0))
    assert idx.min() >= 0 and idx.max() < 5


def test_replay_save_load_round_trip(tmp_path):
    mem = ReplayMemory(capacity=6, n_successors=3)
    rng = np.random.default_rng(1)
    for _ in range(4):
        mem.store(rng.random((2, 5)), rng.integers(0, 6, 2), rng.random((2, 3)), rng.random((2, 3, 5)),
                  rng.random((2, 3)) > 0.5)
    mem.save(tmp_path / "r.npz")
    other = ReplayMemory(capacity=6, n_successors=3)
    other.load(tmp_path / "r.npz")
    assert other.cursor == mem.cursor and len(other) == len(mem)
    for name in ("states", "actions", "rewards", "next_states", "terminal"):
        np.testing.assert_array_equal(getattr(other, name), getattr(mem, name))


def test_train_step_target_is_expected_bellman_backup():
    cfg = TrainConfig(hidden_sizes=[8], gamma=0.9, replay_initial_samples=512, batch_size=512,
                      learning_rate=0.0, optimizer="sgd")
    model = EncounterModel()
    learner = QLearner(cfg, model, torch.device("cpu"))
    rng = np.random.default_rng(0)
    s = model.random_states(4, rng).astype(np.float32)
    a = np.array([0, 1, 2, 5])
    nxt, r, term = model.sample_successors(s, a, 3, rng)
    term[0, 1] = True
    stats = learner.train_step(s, a, r.astype(np.float32), nxt.astype(np.float32), term)
    with torch.no_grad():
        qn = learner.target(torch.as_tensor(nxt, dtype=torch.float32)).max(-1).values.numpy()
    qn[term] = 0.0
    expected = (r + 0.9 * qn).mean(axis=1)
    assert float(stats["target_mean"]) == pytest.approx(expected.mean(), rel=1e-5)


def _weights_tensors(path):
    net, _ = load_weights(path)
    return [p.detach().clone() for p in net.state_dict().values()]


def test_same_seed_same_result(tmp_path, tiny_config):
    a = train(tiny_config, tmp_path / "a", progress=False, export=False)
    b = train(tiny_config, tmp_path / "b", progress=False, export=False)
    for x, y in zip(_weights_tensors(a), _weights_tensors(b)):
        torch.testing.assert_close(x, y, rtol=0, atol=0)
    c = train(dataclasses.replace(tiny_config, seed=4), tmp_path / "c", progress=False, export=False)
    assert any(not torch.equal(x, y) for x, y in zip(_weights_tensors(a), _weights_tensors(c)))


def test_resume_continues_exactly(tmp_path, tiny_config):
    cfg = dataclasses.replace(tiny_config, checkpoint_every_updates=60)
    full = train(cfg, tmp_path / "full", progress=False, export=False)
    train(dataclasses.replace(cfg, total_updates=60), tmp_path / "half", progress=False, export=False)
    resumed = train(cfg, tmp_path / "half", resume=True, progress=False, export=False)
    assert resumed == tmp_path / "half" / "weights.pt"
    for x, y in zip(_weights_tensors(full), _weights_tensors(resumed)):
        torch.testing.assert_close(x, y, rtol=0, atol=0)
    log = (tmp_path / "half" / "train_log.csv").read_text().splitlines()
    updates = [int(line.split(",")[0]) for line in log[1:]]
    assert updates == sorted(set(updates)) and updates[-1] == 120


def test_the_weights_file_records_the_checksum_of_its_first_steps(tmp_path, tiny_config):
    # what a guard of a re-made trained policy checks: a run stopped after the first updates
    # gives the checksum the full run recorded (also through a resume); another seed another
    import acas_trainer.train as train_module

    cfg = dataclasses.replace(tiny_config, checkpoint_every_updates=60)
    _, meta = load_weights(train(cfg, tmp_path / "full", progress=False, export=False))
    recorded = meta["training"]["first_steps"]
    assert recorded["steps"] == train_module.FIRST_STEPS and len(recorded["sha256"]) == 64
    assert train(cfg, tmp_path / "first", progress=False, export=False, first_steps_only=True) == recorded["sha256"]
    train(dataclasses.replace(cfg, total_updates=60), tmp_path / "half", progress=False, export=False)
    _, resumed = load_weights(train(cfg, tmp_path / "half", resume=True, progress=False, export=False))
    assert resumed["training"]["first_steps"] == recorded
    other = train(dataclasses.replace(cfg, seed=4), tmp_path / "seed4", progress=False, export=False,
                  first_steps_only=True)
    assert other != recorded["sha256"]
    with pytest.raises(ValueError, match="first_steps_only"):
        train(dataclasses.replace(cfg, total_updates=10), tmp_path / "short", progress=False, first_steps_only=True)


def test_sigkill_then_resume_from_checkpoint(tmp_path):
    """A real acas-train process killed with SIGKILL resumes from its last checkpoint."""
    run = tmp_path / "run"
    args = [sys.executable, "-m", "acas_trainer.train", "--out", str(run), "--no-progress", "--no-eval",
            "--total_updates", "100000", "--hidden_sizes", "16,16", "--replay_initial_samples", "1000",
            "--replay_capacity", "5000", "--batch_size", "64", "--n_successors", "4",
            "--checkpoint_every_updates", "100", "--torch_threads", "1", "--log_every_updates", "50"]
    proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not (run / "checkpoint.pt").exists():
        time.sleep(0.2)
    time.sleep(1.0)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert (run / "checkpoint.pt").exists(), proc.stderr.read().decode()
    state = torch.load(run / "checkpoint.pt", weights_only=True)
    done = state["learner"]["updates"]
    assert done >= 100
    out = subprocess.run([sys.executable, "-m", "acas_trainer.train", "--resume", str(run), "--no-progress",
                          "--no-eval", "--total_updates", str(done + 50)], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    assert f"resumed {run} at update {done:,}" in out.stderr
    _, meta = load_weights(run / "weights.pt")
    assert meta["training"]["updates"] == done + 50


def test_cli_refuses_to_overwrite_and_validates(tmp_path, tiny_config):
    train(tiny_config, tmp_path / "r", progress=False, export=False)
    out = subprocess.run([sys.executable, "-m", "acas_trainer.train", "--out", str(tmp_path / "r")],
                         capture_output=True, text=True)
    assert out.returncode == 2 and "already holds a run" in out.stderr
    out = subprocess.run([sys.executable, "-m", "acas_trainer.train", "--out", str(tmp_path / "x"),
                          "--gamma", "1.5"], capture_output=True, text=True)
    assert out.returncode == 2 and "gamma must be in (0, 1]" in out.stderr


def test_help_documents_every_field():
    out = subprocess.run([sys.executable, "-m", "acas_trainer.train", "--help"], capture_output=True, text=True)
    assert out.returncode == 0
    for f in dataclasses.fields(TrainConfig):
        if f.name not in ("model", "costs"):
            assert f"--{f.name}" in out.stdout
    assert "Target_Freq" in out.stdout and "--model.r_min_m" in out.stdout and "--costs.reversal" in out.stdout
    assert "Minimum allowable separation" in " ".join(out.stdout.split())


def test_config_defaults_are_the_documented_paper_preset():
    import yaml

    from tests.conftest import REPO_ROOT

    preset = yaml.safe_load((REPO_ROOT / "config" / "train" / "paper.yaml").read_text())
    defaults = TrainConfig().to_dict()
    for key, value in preset.items():
        # the preset fixes the thread count (a bit-for-bit re-make of the shipped network); a
        # run's default uses every core
        if key not in ("model", "torch_threads"):
            assert defaults[key] == value, key
    assert preset["torch_threads"] == 1


def test_coherent_training_learns_one_value_per_mode_and_resumes_exactly(tmp_path, tiny_config):
    from acas_dqn_ros.core.export import NNetModel
    from acas_dqn_ros.core.policy import QNetworkPolicy

    cfg = dataclasses.replace(tiny_config, policy_kind="coherent", checkpoint_every_updates=60)
    full = train(cfg, tmp_path / "full", progress=False)
    train(dataclasses.replace(cfg, total_updates=60), tmp_path / "half", progress=False, export=False)
    resumed = train(cfg, tmp_path / "half", resume=True, progress=False, export=False)
    for x, y in zip(_weights_tensors(full), _weights_tensors(resumed)):
        torch.testing.assert_close(x, y, rtol=0, atol=0)  # trajectory modes are restored too
    policy = QNetworkPolicy.from_file(full)
    assert policy.output_space.kind == "coherent" and policy.network.n_outputs == NUM_MODES
    assert policy.metadata["outputs"]["costs"] == cfg.costs.to_dict()
    advisor = Advisor(policy, 0.0)
    states = EncounterModel().random_states(200, np.random.default_rng(2))
    mode = mode_by_name("STRAIGHT/left")
    nnet = NNetModel(full.with_name("weights.mode_STRAIGHT_left.nnet"))
    np.testing.assert_allclose(nnet.evaluate(states), advisor.q_values(states, mode), atol=1e-5)


def test_a_kill_between_replay_and_checkpoint_keeps_the_pair_consistent(tmp_path, tiny_config, monkeypatch):
    """The replay memory of a checkpoint is the one saved with it, whatever moment a kill hits."""
    import acas_trainer.train as train_module

    cfg = dataclasses.replace(tiny_config, checkpoint_every_updates=60)
    run = tmp_path / "run"
    train(dataclasses.replace(cfg, total_updates=60), run, progress=False, export=False)
    saved = torch.load(run / "checkpoint.pt", weights_only=True)
    real_save = torch.save

    class Killed(Exception):
        pass

    def killed_while_saving_the_checkpoint(obj, path, *args, **kwargs):
        if Path(path).name.startswith("checkpoint.tmp"):
            raise Killed  # the new replay file is on disk, the new checkpoint is not
        return real_save(obj, path, *args, **kwargs)

    monkeypatch.setattr(train_module.torch, "save", killed_while_saving_the_checkpoint)
    with pytest.raises(Killed):
        train(cfg, run, resume=True, progress=False, export=False)
    monkeypatch.setattr(train_module.torch, "save", real_save)
    state = torch.load(run / "checkpoint.pt", weights_only=True)
    assert state["learner"]["updates"] == saved["learner"]["updates"] == 60
    replay = np.load(run / state["replay_file"])
    assert len(replay["actions"]) == min(state["learner"]["samples"], cfg.replay_capacity)
    # and the run resumes to the weights of an uninterrupted one
    resumed = train(cfg, run, resume=True, progress=False, export=False)
    full = train(cfg, tmp_path / "full", progress=False, export=False)
    for x, y in zip(_weights_tensors(full), _weights_tensors(resumed)):
        torch.testing.assert_close(x, y, rtol=0, atol=0)
