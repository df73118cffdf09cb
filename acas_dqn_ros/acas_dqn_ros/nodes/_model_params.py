"""The encounter-model parameters shared by the nodes that move aircraft (model.*)."""
from __future__ import annotations

import dataclasses

from ..common import declare
from ..core.config import EncounterModelConfig
from ..core.scenario import load_scenario


def declare_model(node) -> EncounterModelConfig:
    """model.<field> parameters, defaults from EncounterModelConfig (the paper's values)."""
    defaults = EncounterModelConfig()
    values = {}
    for f in dataclasses.fields(EncounterModelConfig):
        values[f.name] = declare(node, f"model.{f.name}", float(getattr(defaults, f.name)),
                                 f"encounter model: {f.name}", read_only=True, min_value=0.0, max_value=1.0e7)
    return EncounterModelConfig(**values)


def declare_scenario(node, model):
    name = declare(node, "scenario", "head_on", "scenario name in config/scenarios or a YAML path",
                   read_only=True)
    return load_scenario(name, model)
