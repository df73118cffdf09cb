"""The shipped default network is what its documented command makes with the code of today:
its first steps, re-run from the config, seed and thread count its weights file records, on
the score table `./setup.sh` solves, give the checksum the file records (a change that moves
the random stream, the sampling, the network or the table fails here, before anyone ships
a policy that no command re-makes)."""
from pathlib import Path

import pytest
import torch

from acas_dqn_ros.core.policy import default_policy_path
from acas_trainer.distill import DistillConfig, distill, load_tables, table_codes_sha256
from acas_trainer.make_default import DEFAULT_DISTILL_CONFIG

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def shipped_default():
    return torch.load(default_policy_path("dqn", "coherent"), map_location="cpu", weights_only=True)


def test_the_shipped_default_records_how_to_remake_it(shipped_default):
    training = shipped_default["training"]
    assert training["method"] == "distillation"
    assert training["torch_threads"] >= 1 and shipped_default["train_config"]["distill"]["torch_threads"] >= 1, \
        "a bit-for-bit re-make needs the thread count fixed in the config"
    assert len(training["first_steps"]["sha256"]) == 64 and len(training["table_codes_sha256"]) == 64


def test_the_first_steps_of_the_shipped_default_remake_bit_for_bit(shipped_default, tmp_path):
    training = shipped_default["training"]
    config = DistillConfig(**shipped_default["train_config"]["distill"])
    table_path = REPO / config.table
    assert table_path.exists(), f"{table_path} missing: ./setup.sh solves it"
    tables, _ = load_tables(table_path)
    recorded_kinds = shipped_default.get("kinds", {}).get("tables_codes_sha256")
    if recorded_kinds is not None:  # a network of both kinds: the kind solve's two tables
        assert [table_codes_sha256(t) for t in tables] == recorded_kinds, \
            "the kinds' tables that `acas-solve-table --config config/table/coherent.yaml` makes are not the " \
            "ones the shipped default was distilled from"
    assert table_codes_sha256(tables[-1]) == training["table_codes_sha256"], \
        "the score table that `acas-solve-table --config config/table/coherent.yaml` makes is not the one " \
        "the shipped default was distilled from"
    config.table = str(table_path)
    config.eval_encounters = 0
    threads = torch.get_num_threads()
    try:
        checksum = distill(config, tmp_path / "first", progress=False, first_steps_only=True)
    finally:
        torch.set_num_threads(threads)
    assert checksum == training["first_steps"]["sha256"], \
        "the first steps of the shipped default's distillation no longer re-make bit for bit"


def test_the_documented_config_is_the_one_the_shipped_default_records(shipped_default):
    # `acas-distill --config config/distill/coherent_kinds.yaml` (acas-make-default's) must be the run that made it
    import yaml

    documented = yaml.safe_load((REPO / DEFAULT_DISTILL_CONFIG).read_text())
    recorded = shipped_default["train_config"]["distill"]
    assert {key: recorded[key] for key in documented} == documented
    # and the decision rule it records is the config's
    assert shipped_default["decision_rule"]["reversal_margin"] == documented.get("reversal_margin", 0.0)


# The Q-learning networks: `acas-train --config config/train/<preset>.yaml` re-makes each bit for bit.
TRAINED = [("paper", "paper.yaml"), ("coherent_qlearning", "coherent.yaml")]


def _shipped_network(name: str) -> dict:
    from acas_dqn_ros.core.policy import _weights_dir
    return torch.load(_weights_dir() / f"acas_dqn_{name}.pt", map_location="cpu", weights_only=True)


@pytest.mark.parametrize("name,preset", TRAINED)
def test_the_first_updates_of_each_shipped_q_learning_network_remake_bit_for_bit(name, preset, tmp_path):
    from acas_trainer.config import TrainConfig
    from acas_trainer.train import train

    shipped = _shipped_network(name)
    training = shipped["training"]
    assert training["torch_threads"] == shipped["train_config"]["torch_threads"] == 1, \
        "a bit-for-bit re-make needs the thread count fixed in the config"
    config = TrainConfig.from_dict(shipped["train_config"])
    config.eval_encounters = 0
    threads = torch.get_num_threads()
    try:
        checksum = train(config, tmp_path / "first", progress=False, export=False, first_steps_only=True)
    finally:
        torch.set_num_threads(threads)
    assert checksum == training["first_steps"]["sha256"], \
        f"the first updates of acas_dqn_{name}.pt no longer re-make bit for bit (config/train/{preset})"


@pytest.mark.parametrize("name,preset", TRAINED)
def test_each_q_learning_preset_is_the_config_its_shipped_network_records(name, preset):
    import yaml
    from acas_trainer.config import TrainConfig

    documented = TrainConfig.from_dict(yaml.safe_load((REPO / "config" / "train" / preset).read_text()))
    recorded = TrainConfig.from_dict(_shipped_network(name)["train_config"])
    assert documented.to_dict() == recorded.to_dict()
