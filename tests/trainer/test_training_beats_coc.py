"""A short real training run (torch, the real model, the real trainer) that the closed-loop
evaluator shows beats unequipped flight, with its exports agreeing with the weights."""
import json

import numpy as np
import pytest
from acas_dqn_ros.core.advisor import Advisor
from acas_dqn_ros.core.encounter_sets import EncounterSetConfig
from acas_dqn_ros.core.evaluate import evaluate_policies
from acas_dqn_ros.core.export import NNetModel
from acas_dqn_ros.core.model import EncounterModel
from acas_dqn_ros.core.policy import QNetworkPolicy
from acas_trainer.config import TrainConfig
from acas_trainer.train import train

pytestmark = pytest.mark.slow


def test_short_training_run_beats_coc(tmp_path):
    cfg = TrainConfig(seed=1, total_updates=3000, hidden_sizes=[32, 32], replay_initial_samples=5000,
                      replay_capacity=100_000, batch_size=256, n_successors=8, target_update_every=200,
                      epsilon_decay_samples=40_000, log_every_updates=100, eval_encounters=0, checkpoint_every_s=1e9)
    weights = train(cfg, tmp_path / "run", progress=False)
    policy = QNetworkPolicy.from_file(weights, name="short_run")
    model = EncounterModel(policy.model_config)
    report = evaluate_policies([Advisor(policy, 0.0)], model, [EncounterSetConfig("conflict", 4000, 21)])
    coc = report["policies"]["COC"]["conflict"]
    dqn = report["policies"]["short_run"]["conflict"]
    assert dqn["p_nmac"] < 0.6 * coc["p_nmac"], json.dumps(report["policies"], indent=1)
    assert dqn["mean_min_separation_m"] > coc["mean_min_separation_m"]
    # the run's exports (written by train) give the network's Q-values
    import onnxruntime as ort
    states = model.random_states(256, np.random.default_rng(0))
    q = policy.values(states)
    sess = ort.InferenceSession(str(weights.with_suffix(".onnx")), providers=["CPUExecutionProvider"])
    np.testing.assert_allclose(sess.run(["q_values"], {"state": states.astype(np.float32)})[0], q, atol=1e-5)
    np.testing.assert_allclose(NNetModel(weights.with_suffix(".nnet")).evaluate(states), q, atol=1e-5)
    assert (tmp_path / "run" / "train_log.csv").read_text().count("\n") == 31
