"""The encounter-model parameters shared by the nodes that move aircraft (model.*)."""
from __future__ import annotations

import dataclasses

from ..common import declare
from ..core.config import EncounterModelConfig
from ..core.model import EncounterModel
from ..core.scenario import load_scenario
from ..core.timing import DEFAULT_ENCOUNTER_START_S, PeriodClock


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


def declare_flight(node, noise: str):
    """Parameters shared by the nodes that fly aircraft. Returns (model, scenario, seed);
    sets node.rate_hz, node.frame_id, node.start_s and node.periods (the PeriodClock)."""
    model = EncounterModel(declare_model(node))
    scenario = declare_scenario(node, model)
    model = scenario.world_model(model)
    node.rate_hz = declare(node, "publish_rate_hz", 10.0, "state publication rate (ROS clock), Hz",
                           read_only=True, min_value=0.1, max_value=1000.0)
    node.frame_id = declare(node, "frame_id", "map", "local ENU frame of the published states", read_only=True)
    seed = declare(node, "seed", -1, f"{noise} seed; -1: the scenario's", read_only=True,
                   min_value=-1, max_value=2**31 - 1)
    node.start_s = declare(node, "encounter_start_s", DEFAULT_ENCOUNTER_START_S, "ROS time at which the encounter starts, s: a "
                           "multiple of the advisory period; 0: the period in progress at the first clock reading",
                           read_only=True, min_value=0.0, max_value=1.0e10)
    node.periods = PeriodClock(model.config.dt_s)
    node.periods.check_start(node.start_s)
    return model, scenario, (scenario.seed if seed < 0 else seed)
