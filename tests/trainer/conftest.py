import pytest
from acas_trainer.config import TrainConfig


@pytest.fixture
def tiny_config():
    """A seconds-long real training configuration."""
    return TrainConfig(seed=3, total_updates=120, hidden_sizes=[16, 16], replay_initial_samples=1000,
                       replay_capacity=4000, batch_size=64, n_successors=4, target_update_every=40,
                       epsilon_decay_samples=3000, log_every_updates=20, checkpoint_every_s=1e9,
                       eval_encounters=0, torch_threads=1)
