"""Encounter scenarios (config/scenarios/*.yaml) and their reference run in the core model.

A scenario places the ownship and one or more intruders in a local ENU frame. The ROS
graph flies it with the nodes; `fly_scenario` flies it here with the same world-frame
dynamics and the same seeded noise streams, which is what the graph is checked against.
"""
from __future__ import annotations

import os
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from .actions import COC
from .advisor import INITIAL_MODE, Advisor
from .config import EncounterModelConfig
from .cycle import BeliefTrack, update_track_beliefs
from .encounter_sets import EncounterSetConfig, make_encounter_set, world_model
from .intruders import INTRUDER_KINDS, IntruderModel
from .model import EncounterModel
from .timing import PeriodClock
from .world import (EncounterSeparation, Kinematics, OwnshipPilot, SeparationLimits, StraightFlyer, VerticalPlan,
                    noise_stream, relative_to, vertical_at)


@dataclass(frozen=True)
class AircraftSpec:
    aircraft_id: str
    x_m: float
    y_m: float
    heading_deg: float
    speed_mps: float
    altitude_m: float = 0.0
    """Altitude above the frame's origin at the start (m, up; YAML altitude_m)."""
    vertical_rate_mps: float = 0.0
    """Planned vertical rate (m/s, up; YAML vertical_rate_mps)."""
    level_off_m: float | None = None
    """Altitude at which the climb or descent ends (YAML level_off_m; none: held throughout)."""
    altitude_unknown: bool = False
    """The aircraft is a track without altitude (a non-cooperative intruder; YAML altitude_unknown)."""

    def kinematics(self, t_s: float) -> Kinematics:
        return Kinematics(t_s, float(self.x_m), float(self.y_m), float(np.deg2rad(self.heading_deg)),
                          float(self.speed_mps), float(self.altitude_m), float(self.vertical_rate_mps),
                          not self.altitude_unknown)

    def vertical_plan(self) -> VerticalPlan:
        return VerticalPlan(float(self.vertical_rate_mps), self.level_off_m)


@dataclass(frozen=True)
class Scenario:
    name: str
    ownship: AircraftSpec
    intruders: tuple[AircraftSpec, ...]
    duration_s: float = 120.0
    seed: int = 0
    description: str = ""
    source: str = field(default="", compare=False)
    equipped_intruders: bool = False
    """Every intruder runs the policy too, as its own ownship: its own pilot model, mode and
    view of the others (in the ROS graph: its own namespace, named after its id)."""
    intruder_model: IntruderModel = field(default_factory=IntruderModel)
    """How the unequipped intruders fly (YAML `intruder_model:` with the evaluator's
    IntruderModel fields: kind random_turn or manoeuvre, bank_noise_deg, ...): straight by
    default."""

    world: dict = field(default_factory=dict)
    """Encounter-model fields of the world the aircraft fly in, over the policy's (YAML
    `world:`), for traffic outside the policy's own envelope: a 60 m/s intruder's speed walk is
    clipped to the world's intruder speeds, not to the main policy's."""

    def world_model(self, model: EncounterModel) -> EncounterModel:
        """model as the world this scenario's aircraft fly (EncounterModelConfig.as_world, with
        its world fields; model itself when that changes nothing)."""
        world = model.config.as_world(**self.world)
        return model if world == model.config else EncounterModel(world)

    @property
    def aircraft_ids(self) -> list[str]:
        return [self.ownship.aircraft_id] + [i.aircraft_id for i in self.intruders]

    def aircraft(self, aircraft_id: str) -> tuple[int, AircraftSpec]:
        """(noise-stream index, spec) of an aircraft by id ('' is the ownship)."""
        specs = (self.ownship,) + self.intruders
        for index, spec in enumerate(specs):
            if spec.aircraft_id == aircraft_id or (not aircraft_id and index == 0):
                return index, spec
        raise ValueError(f"scenario {self.name} has no aircraft {aircraft_id!r}; it has {', '.join(self.aircraft_ids)}")


def config_dir() -> Path:
    """The project's config folder: $ACAS_DQN_CONFIG, the installed share folder, or the
    source checkout's `config/`."""
    candidates = []
    if os.environ.get("ACAS_DQN_CONFIG"):
        candidates.append(Path(os.environ["ACAS_DQN_CONFIG"]))
    candidates.append(Path(__file__).resolve().parents[3] / "config")
    candidates.append(Path(sys.prefix) / "share" / "acas_dqn_ros" / "config")
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if prefix:
            candidates.append(Path(prefix) / "share" / "acas_dqn_ros" / "config")
    for c in candidates:
        if (c / "scenarios").is_dir():
            return c
    raise FileNotFoundError("acas-dqn config folder not found; set ACAS_DQN_CONFIG to the repository's config/")


def scenario_names() -> list[str]:
    return sorted(p.stem for p in (config_dir() / "scenarios").glob("*.yaml"))


def _aircraft(spec: dict, where: str,
              max_rate_mps: float = EncounterModelConfig().own_vertical_rate_max_mps) -> AircraftSpec:
    try:
        level_off = spec.get("level_off_m")
        out = AircraftSpec(str(spec["id"]), float(spec["x_m"]), float(spec["y_m"]), float(spec["heading_deg"]),
                           float(spec["speed_mps"]), float(spec.get("altitude_m", 0.0)),
                           float(spec.get("vertical_rate_mps", 0.0)), None if level_off is None else float(level_off),
                           bool(spec.get("altitude_unknown", False)))
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise ValueError(f"{where}: needs id, x_m, y_m, heading_deg, speed_mps (optional altitude_m, "
                         f"vertical_rate_mps, level_off_m, altitude_unknown) ({exc})") from exc
    if not all(np.isfinite([out.altitude_m, out.vertical_rate_mps])) or abs(out.vertical_rate_mps) > max_rate_mps:
        raise ValueError(f"{where}: vertical_rate_mps must be finite and within +-{max_rate_mps} m/s "
                         f"(small drones), altitude_m finite")
    return out


def random_conflict(seed: int, model: EncounterModel, t_cpa_s=(40.0, 80.0), miss_m=(0.0, 150.0)):
    """One conflict drawn like the evaluator's (its default traffic class: both aircraft at
    10-20 m/s, whatever the policy's envelope), ownship at the origin heading east."""
    cfg = EncounterSetConfig("random", 1, int(seed), float(t_cpa_s[0]), float(t_cpa_s[1]), float(miss_m[0]),
                             float(miss_m[1]))
    enc = make_encounter_set(cfg, world_model(cfg, model))
    r, theta, psi, v_own, v_int = enc.initial_states[0]
    own = AircraftSpec("ownship", 0.0, 0.0, 0.0, float(v_own))
    intruder = AircraftSpec("intruder_1", float(r * np.cos(theta)), float(r * np.sin(theta)),
                            float(np.rad2deg(psi)), float(v_int))
    return own, intruder, float(enc.t_cpa_s[0])


def load_scenario(name_or_path: str, model: EncounterModel | None = None) -> Scenario:
    path = Path(name_or_path)
    if not path.suffix:
        path = config_dir() / "scenarios" / f"{name_or_path}.yaml"
    if not path.is_file():
        names = ", ".join(scenario_names()) if path.parent.is_dir() else "?"
        raise FileNotFoundError(f"scenario {name_or_path!r} not found ({path}); known: {names}")
    data = yaml.safe_load(path.read_text()) or {}
    name = str(data.get("name", path.stem))
    if "random_conflict" in data:
        rc = data["random_conflict"] or {}
        model = model or EncounterModel()
        own, intruder, t_cpa = random_conflict(int(rc.get("seed", 0)), model,
                                               rc.get("t_cpa_s", (40.0, 80.0)), rc.get("miss_m", (0.0, 150.0)))
        intruders = (intruder,)
        # whole advisory periods, 40 s past the closest approach at least
        duration = float(data.get("duration_s", PeriodClock(model.config.dt_s).whole_periods(t_cpa + 40.0)))
    else:
        own = _aircraft(data.get("ownship", {}), f"{path}: ownship")
        raw = data.get("intruders") or []
        if not raw:
            raise ValueError(f"{path}: a scenario needs at least one intruder")
        rate_cap = float((data.get("world") or {}).get("intruder_vertical_rate_max_mps",
                                                       EncounterModelConfig().intruder_vertical_rate_max_mps))
        intruders = tuple(_aircraft(s, f"{path}: intruder {i}", rate_cap) for i, s in enumerate(raw))
        duration = float(data.get("duration_s", 120.0))
    ids = [own.aircraft_id] + [i.aircraft_id for i in intruders]
    if len(set(ids)) != len(ids):
        raise ValueError(f"{path}: aircraft ids must be unique, got {ids}")
    equipped = bool(data.get("equipped_intruders", False))
    if equipped:
        bad = [i for i in ids if not i.isidentifier()]
        if bad:
            raise ValueError(f"{path}: equipped aircraft name their namespaces: ids must be ROS names, got {bad}")
    raw_model = dict(data.get("intruder_model") or {})
    try:
        kind = str(raw_model.pop("kind", "straight"))
        if kind == "equipped":
            raise ValueError("an equipped intruder is equipped_intruders: true")
        intruder_model = IntruderModel.of(kind, kind, **{k: float(v) for k, v in raw_model.items()})
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{path}: intruder_model: {exc} (kind one of {', '.join(INTRUDER_KINDS[:3])}; fields "
                         "bank_noise_deg, turn_start_prob, turn_bank_deg, turn_periods, vertical_change_prob, "
                         "vertical_rate_mps, vertical_periods)") from None
    world = {str(k): float(v) for k, v in (data.get("world") or {}).items()}
    try:
        EncounterModelConfig(**world)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{path}: world: {exc}") from None
    return Scenario(name, own, intruders, duration, int(data.get("seed", 0)), str(data.get("description", "")),
                    str(path), equipped, intruder_model, world)


@dataclass
class ScenarioResult:
    min_separation_m: dict[str, float]
    advisories: list[int]
    modes: list[int] = field(default_factory=list)
    """The mode after each period's advisory (core.advisor.MODES)."""
    intruder_advisories: dict[str, list[int]] = field(default_factory=dict)
    """Equipped intruders: each one's advisories, by id."""
    cylinder_separation_m: dict[str, float] = field(default_factory=dict)
    """Closest horizontal approach while within the NMAC's vertical limit (inf: never), by id:
    an NMAC is this under nmac_m."""

    @property
    def overall_min_separation_m(self) -> float:
        return min(self.min_separation_m.values())


def _scenario_separation(scenario: Scenario, model: EncounterModel, start_time_s: float) -> EncounterSeparation:
    clock = PeriodClock(model.config.dt_s)
    clock.check_start(start_time_s)
    return EncounterSeparation(clock, start_time_s, None, SeparationLimits.of_model(model.config))


def _result(scenario: Scenario, sep: EncounterSeparation, advisories: list[int], modes: list[int],
            intruder_advisories: dict[str, list[int]] | None = None) -> ScenarioResult:
    figures = {spec.aircraft_id: sep.figures(spec.aircraft_id) for spec in scenario.intruders}
    return ScenarioResult({k: float(f.range_m) for k, f in figures.items()}, advisories, modes,
                          intruder_advisories or {}, {k: float(f.nmac_range_m) for k, f in figures.items()})


class _TrackBeliefs:
    """Each aircraft's belief over the kind of every other one it sees, as the advisory node's
    cycle carries it per track (core.cycle.update_track_beliefs), for a policy over the
    intruder's kind; for any other policy, none."""

    def __init__(self, advisor: Advisor | None, n_tracks: int, period_s: float):
        self.belief = None if advisor is None else getattr(advisor, "kind_belief", None)
        self.tracks = [BeliefTrack() for _ in range(n_tracks)]
        self.period_s = period_s

    def read(self, states: list[Kinematics]) -> np.ndarray | None:
        """The beliefs after reading each track's state at this period's start (None: no belief)."""
        if self.belief is None:
            return None
        for track, state in zip(self.tracks, states):
            track.kin = state
        update_track_beliefs(self.belief, self.tracks, self.period_s)
        return np.array([t.belief for t in self.tracks])


def fly_scenario(scenario: Scenario, model: EncounterModel, advisor: Advisor | None = None,
                 fusion: str | None = None, start_time_s: float = 0.0, initial_mode: int = INITIAL_MODE) -> ScenarioResult:
    """Fly a scenario closed loop in the world frame; advisor None is unequipped (COC).

    Advisory k is chosen from the state at the start of period k and held for the period,
    as the ROS graph does; noise comes from the scenario seed's per-aircraft streams.
    start_time_s is a period boundary (the clock the ROS graph's periods follow). The
    separation is measured by core.world.EncounterSeparation, as the encounter monitor's. A
    policy over the intruder's kind carries a belief per track as the node's cycle does.
    """
    model = scenario.world_model(model)
    c = model.config
    sep = _scenario_separation(scenario, model, start_time_s)
    own = OwnshipPilot(model, scenario.ownship.kinematics(start_time_s), noise_stream(scenario.seed, 0),
                       scenario.ownship.vertical_plan())
    if scenario.equipped_intruders:
        return _fly_equipped(scenario, model, advisor, fusion, start_time_s, own, sep)
    intruders = [StraightFlyer(model, spec.kinematics(start_time_s), noise_stream(scenario.seed, i + 1),
                               scenario.intruder_model, spec.vertical_plan()) for i, spec in enumerate(scenario.intruders)]
    advisories = []
    modes = []
    mode = int(initial_mode)
    beliefs = _TrackBeliefs(advisor, len(intruders), c.dt_s)
    for _ in range(PeriodClock(c.dt_s).n_periods(scenario.duration_s)):
        code = COC
        if advisor is not None:
            states = np.stack([relative_to(own.state, i.state) for i in intruders])
            tau = advisor.tau_s(*vertical_at(own.state, [i.state for i in intruders], own.state.t_s))
            code, mode, _ = advisor.decide_fused(states, mode, fusion, tau,
                                                 kind_share=beliefs.read([i.state for i in intruders]))
        modes.append(mode)
        own.begin_period(code)
        sep.offer_ownship(own.state)
        for spec, intr in zip(scenario.intruders, intruders):
            sep.offer_intruder(spec.aircraft_id, intr.state)
        advisories.append(code)
        own.end_period()
        for intr in intruders:
            intr.end_period()
    return _result(scenario, sep, advisories, modes)


def _fly_equipped(scenario: Scenario, model: EncounterModel, advisor: Advisor | None, fusion: str | None,
                  start_time_s: float, own: OwnshipPilot, sep: EncounterSeparation) -> ScenarioResult:
    """Every aircraft a pilot following its own advisories (advisor None: all COC): each
    decides from its own view of all the others, with its own mode."""
    c = model.config
    pilots = [own] + [OwnshipPilot(model, spec.kinematics(start_time_s), noise_stream(scenario.seed, i + 1),
                                   spec.vertical_plan()) for i, spec in enumerate(scenario.intruders)]
    ids = scenario.aircraft_ids
    modes = [INITIAL_MODE] * len(pilots)
    beliefs = [_TrackBeliefs(advisor, len(pilots) - 1, c.dt_s) for _ in pilots]
    advisories: dict[str, list[int]] = {i: [] for i in ids}
    own_modes = []
    for _ in range(PeriodClock(c.dt_s).n_periods(scenario.duration_s)):
        codes = []
        for k, pilot in enumerate(pilots):
            code = COC
            if advisor is not None:
                rest = [p.state for j, p in enumerate(pilots) if j != k]
                others = np.stack([relative_to(pilot.state, r) for r in rest])
                tau = advisor.tau_s(*vertical_at(pilot.state, rest, pilot.state.t_s))
                code, modes[k], _ = advisor.decide_fused(others, modes[k], fusion, tau,
                                                         kind_share=beliefs[k].read(rest))
            codes.append(code)
        own_modes.append(modes[0])
        for pilot, code, aircraft_id in zip(pilots, codes, ids):
            pilot.begin_period(code)
            advisories[aircraft_id].append(code)
        sep.offer_ownship(own.state)
        for spec, pilot in zip(scenario.intruders, pilots[1:]):
            sep.offer_intruder(spec.aircraft_id, pilot.state)
        for pilot in pilots:
            pilot.end_period()
    return _result(scenario, sep, advisories[ids[0]], own_modes, {i: advisories[i] for i in ids[1:]})
