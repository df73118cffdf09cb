"""A study file (config/studies/*.yaml): its schema, its points and its trials."""
from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml
from acas_dqn_ros.core.encounter_sets import DEFAULT_MIN_CLOSING_MPS, DEFAULT_POST_CPA_S, INTRUDER_CLASSES

KINDS = {"table": ("acas_trainer.table_solve", "table.npz"), "train": ("acas_trainer.train", "weights.pt")}
RESULT_FILE = "result.json"
SHIP_BACK_SKIP = ("replay", ".tmp")  # large scratch files stay on the worker


@dataclass
class Study:
    name: str
    kind: str
    base_config: Path
    vary: dict
    seeds: list[int]
    search: str = "grid"
    random_points: int = 0
    random_seed: int = 0
    overrides: dict = field(default_factory=dict)
    eval_encounters: int = 20000
    eval_seed: int = 12345
    eval_intruders: list[str] = field(default_factory=lambda: ["straight"])
    """Intruder models every trial's policy is flown against (acas-eval --intruders)."""
    eval_flags: dict = field(default_factory=dict)
    """More of acas-eval's set choices: min_closing_mps, post_cpa_s (default: acas-eval's)."""
    eval_traffic: str = ""
    """The traffic class every trial is flown on (acas-eval --traffic; empty: acas-eval's)."""
    eval_own_speed_mps: tuple[float, float] | None = None
    """The ownship's speeds in the sets (acas-eval --own-speed; None: the class's)."""
    num_cpus: float = 1.0
    memory_mb: int = 2000
    retries: int = 1
    timeout_s: float = 3600.0
    description: str = ""

    def points(self) -> list[dict]:
        keys = list(self.vary)
        if self.search == "grid":
            for k, v in self.vary.items():
                if not isinstance(v, list) or not v:
                    raise ValueError(f"study {self.name}: a grid needs a non-empty list of values for {k}")
            return [dict(zip(keys, combo)) for combo in itertools.product(*(self.vary[k] for k in keys))]
        rng = np.random.default_rng(self.random_seed)
        out = []
        for _ in range(self.random_points):
            point = {}
            for k, spec in self.vary.items():
                if isinstance(spec, list):
                    point[k] = spec[int(rng.integers(len(spec)))]
                elif "uniform" in spec:
                    point[k] = round(float(rng.uniform(*spec["uniform"])), 6)
                elif "log_uniform" in spec:
                    lo, hi = spec["log_uniform"]
                    point[k] = round(float(math.exp(rng.uniform(math.log(lo), math.log(hi)))), 6)
                else:
                    raise ValueError(f"study {self.name}: {k}: random values need a list, uniform or log_uniform")
            out.append(point)
        return out

    def eval_sets(self) -> dict:
        """The set choices every trial is flown on: the study's, else acas-eval's defaults
        (traffic and own_speed_mps only when the study sets them, so earlier ids stay)."""
        defaults = {"min_closing_mps": DEFAULT_MIN_CLOSING_MPS, "post_cpa_s": DEFAULT_POST_CPA_S}
        sets = {**defaults, **self.eval_flags}
        if self.eval_traffic:
            sets["traffic"] = self.eval_traffic
        if self.eval_own_speed_mps is not None:
            sets["own_speed_mps"] = list(self.eval_own_speed_mps)
        return sets

    def trials(self) -> list[dict]:
        out = []
        for point in self.points():
            for seed in self.seeds:
                params = {**self.overrides, **point}
                label = ",".join(f"{k.split('.')[-1]}={v}" for k, v in point.items()) + f",seed={seed}"
                key = [self.kind, self.base_config.read_text(), params, seed, self.eval_encounters, self.eval_seed]
                if self.eval_intruders != ["straight"]:  # the ids of earlier studies stay as they were
                    key.append(self.eval_intruders)
                sets = self.eval_sets()
                if sets != SETS_BEFORE_ISSUE_26:  # a trial flown on other sets is another trial
                    key.append(sets)
                digest = hashlib.sha1(json.dumps(key, sort_keys=True).encode()).hexdigest()[:8]
                safe = "".join(c if c.isalnum() or c in "=.,-_" else "_" for c in label)
                out.append({"id": f"{safe}__{digest}", "label": label, "point": point, "params": params, "seed": seed,
                            "kind": self.kind, "base_config": str(self.base_config),
                            "base_config_text": self.base_config.read_text(),  # the worker needs no copy of the repo
                            "eval": {"encounters": self.eval_encounters, "seed": self.eval_seed,
                                     "intruders": list(self.eval_intruders), **self.eval_sets()},
                            "timeout_s": self.timeout_s})
        return out


EVAL_SET_FLAGS = ("min_closing_mps", "post_cpa_s")
"""A study's eval block may set these acas-eval flags."""
SETS_BEFORE_ISSUE_26 = {"min_closing_mps": 5.0, "post_cpa_s": 40.0}
"""The evaluator's sets when the studies in docs/results/studies/ were run: their eval blocks
say so, and their trial ids stay as they were."""

STUDY_FIELDS = {"name", "description", "kind", "base_config", "vary", "seeds", "search", "overrides", "eval",
                "resources", "retries", "timeout_s"}


def load_study(path: Path) -> Study:
    try:
        data = yaml.safe_load(Path(path).read_text()) or {}
    except yaml.YAMLError as exc:
        raise ValueError(f"{path}: not valid YAML: {exc}") from None
    unknown = set(data) - STUDY_FIELDS
    if unknown:
        raise ValueError(f"{path}: unknown field(s) {', '.join(sorted(unknown))}; expected {', '.join(sorted(STUDY_FIELDS))}")
    for key in ("kind", "base_config", "vary"):
        if key not in data:
            raise ValueError(f"{path}: missing field {key!r}")
    if data["kind"] not in KINDS:
        raise ValueError(f"{path}: kind must be one of {', '.join(KINDS)}, got {data['kind']!r}")
    base = Path(data["base_config"])
    if not base.is_absolute():
        root = Path(path).resolve().parents[2]  # config/studies/NAME.yaml -> repository root
        base = (root / base) if (root / base).exists() else (Path(path).resolve().parent / base)
    if not base.is_file():
        raise ValueError(f"{path}: base_config {data['base_config']} not found")
    search = data.get("search", "grid")
    random_points = random_seed = 0
    if isinstance(search, dict):
        random_points, random_seed, search = int(search.get("random", 0)), int(search.get("seed", 0)), "random"
        if random_points < 1:
            raise ValueError(f"{path}: search: random needs a number of points >= 1")
    elif search != "grid":
        raise ValueError(f"{path}: search must be 'grid' or {{random: N, seed: S}}")
    resources = data.get("resources", {}) or {}
    ev = data.get("eval", {}) or {}
    seeds = data.get("seeds", [0])
    if not isinstance(seeds, list) or not seeds:
        raise ValueError(f"{path}: seeds must be a non-empty list")
    traffic = str(ev.get("traffic", "") or "")
    if traffic and traffic not in INTRUDER_CLASSES:
        raise ValueError(f"{path}: eval traffic must be one of {', '.join(INTRUDER_CLASSES)} (got {traffic!r})")
    own_speed = ev.get("own_speed_mps")
    if own_speed is not None:
        if not (isinstance(own_speed, list) and len(own_speed) == 2 and 0 < float(own_speed[0]) <= float(own_speed[1])):
            raise ValueError(f"{path}: eval own_speed_mps must be [MIN, MAX] with 0 < MIN <= MAX (got {own_speed!r})")
        own_speed = (float(own_speed[0]), float(own_speed[1]))
    study = Study(name=str(data.get("name", Path(path).stem)), kind=data["kind"], base_config=base,
                  vary=dict(data["vary"]), seeds=[int(s) for s in seeds], search=search,
                  random_points=random_points, random_seed=random_seed, overrides=dict(data.get("overrides") or {}),
                  eval_encounters=int(ev.get("encounters", 20000)), eval_seed=int(ev.get("seed", 12345)),
                  eval_intruders=[str(m) for m in ev.get("intruders", ["straight"])],
                  eval_flags={k: float(ev[k]) for k in EVAL_SET_FLAGS if k in ev},
                  eval_traffic=traffic, eval_own_speed_mps=own_speed,
                  num_cpus=float(resources.get("num_cpus", 1)), memory_mb=int(resources.get("memory_mb", 2000)),
                  retries=int(data.get("retries", 1)), timeout_s=float(data.get("timeout_s", 3600)),
                  description=str(data.get("description", "")).strip())
    study.trials()  # values that cannot make trials fail here
    return study
