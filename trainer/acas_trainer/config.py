"""Training configuration: a dataclass whose field docstrings are the `--help`.

Presets live as YAML under `config/train/`. Any field can be overridden on the command
line (`--batch_size 256`, `--model.r_min_m 400`, `--hidden_sizes 64,64`).
"""
from __future__ import annotations

import argparse
import ast
import dataclasses
import inspect
import textwrap
import typing
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from acas_dqn_ros.core.advisor import POLICY_KINDS, CoherenceCosts
from acas_dqn_ros.core.config import EncounterModelConfig


class DictConfig:
    """to_dict / from_dict for the trainer's config dataclasses (YAML in, YAML out)."""

    config_kind = "config"

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, values: dict):
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ValueError(f"unknown {cls.config_kind} field(s): {', '.join(unknown)}")
        return cls(**values)


@dataclass
class TrainConfig(DictConfig):
    """DQN training run (paper section III-V, Table 1). The defaults are the `paper` preset
    (config/train/paper.yaml); config/train/paper_table1.yaml is Table 1."""

    config_kind = "training config"

    seed: int = 0
    """Seed of every random generator of the run (numpy, torch); one seed, one result."""
    total_updates: int = 40_000
    """Gradient updates to run; the run ends there."""
    hidden_sizes: list = field(default_factory=lambda: [64, 64, 64])
    """Widths of the hidden ReLU layers, input to output."""
    closest_approach_inputs: bool = False
    """Feed the network the straight-line time to the closest approach, the miss of the
    relative track and the closing speed beside its inputs (core.network; the NNet files take
    them as inputs after the states). False: the inputs alone, the paper's network."""
    replay_initial_samples: int = 50_000
    """D_Initial_Size: samples generated with random actions before training starts."""
    replay_capacity: int = 400_000
    """D_Max_Size: replay memory capacity; the oldest samples go first."""
    samples_per_update: int = 20
    """Train_Freq: new samples generated between two updates (one per parallel trajectory)."""
    batch_size: int = 512
    """Batch_Size: samples per gradient update."""
    n_successors: int = 16
    """Num_Traj: sampled successors per sample for the expected loss, equation (10)."""
    target_update_every: int = 1_000
    """Target_Freq: gradient updates between copies of the online network to the target."""
    gamma: float = 0.97
    """Discount factor."""
    epsilon_start: float = 1.0
    """Exploration rate when epsilon-greedy action choice starts."""
    epsilon_final: float = 0.1
    """Final_Epsilon: exploration rate after the annealing."""
    epsilon_decay_samples: int = 500_000
    """Final_Exploration: generated samples (counted from the first) over which epsilon anneals linearly."""
    optimizer: str = "adamax"
    """Optimizer: adamax (paper), adam or sgd."""
    learning_rate: float = 0.002
    """Optimizer learning rate (Keras' AdaMax default is 0.002)."""
    loss: str = "mse"
    """Loss on the Bellman residual: mse (paper, equation 10) or huber."""
    max_grad_norm: float = 0.0
    """Clip the gradient norm to this value; 0 disables clipping."""
    device: str = "auto"
    """Torch device: auto (CUDA when present, else CPU), cpu or cuda."""
    torch_threads: int = 0
    """CPU threads for torch; 0 uses all cores. The network's bits depend on it: a re-make that
    must match a policy bit for bit sets the count its weights file records
    (training.torch_threads)."""
    checkpoint_every_s: float = 120.0
    """Seconds between resumable checkpoints."""
    checkpoint_every_updates: int = 0
    """Also checkpoint every this many updates (0: off); makes kill-and-resume tests exact."""
    save_replay: bool = True
    """Save the replay memory with each checkpoint; when false a resumed run refills it with random-action samples."""
    log_every_updates: int = 250
    """Updates between logged scalars (CSV, TensorBoard)."""
    eval_encounters: int = 20_000
    """Conflict and benign encounters of the closed-loop evaluation at the end of the run (0: skip)."""
    policy_kind: str = "memoryless"
    """memoryless (the paper's MDP) or coherent (the advisory mode is part of the state, coherence costs apply)."""
    model: EncounterModelConfig = field(default_factory=EncounterModelConfig)
    """Encounter model (reward and dynamics); override fields as --model.NAME."""
    costs: CoherenceCosts = field(default_factory=CoherenceCosts)
    """Coherence costs of the coherent model (reward units per advisory period); override as --costs.NAME."""

    def __post_init__(self) -> None:
        if isinstance(self.model, dict):
            self.model = EncounterModelConfig.from_dict(self.model)
        if isinstance(self.costs, dict):
            self.costs = CoherenceCosts.from_dict(self.costs)
        self.hidden_sizes = [int(h) for h in self.hidden_sizes]
        problems = []
        positive = ("total_updates", "replay_capacity", "samples_per_update", "batch_size",
                    "n_successors", "target_update_every", "log_every_updates")
        for name in positive:
            if getattr(self, name) < 1:
                problems.append(f"{name} must be >= 1")
        if not 0 < self.gamma <= 1:
            problems.append("gamma must be in (0, 1]")
        if not 0 <= self.epsilon_final <= self.epsilon_start <= 1:
            problems.append("need 0 <= epsilon_final <= epsilon_start <= 1")
        if self.replay_initial_samples > self.replay_capacity:
            problems.append("replay_initial_samples cannot exceed replay_capacity")
        if self.replay_initial_samples < self.batch_size:
            problems.append("replay_initial_samples must be at least batch_size")
        if self.optimizer not in ("adamax", "adam", "sgd"):
            problems.append(f"optimizer must be adamax, adam or sgd (got {self.optimizer!r})")
        if self.loss not in ("mse", "huber"):
            problems.append(f"loss must be mse or huber (got {self.loss!r})")
        if self.device not in ("auto", "cpu", "cuda"):
            problems.append(f"device must be auto, cpu or cuda (got {self.device!r})")
        if not self.hidden_sizes or min(self.hidden_sizes) < 1:
            problems.append("hidden_sizes must be positive widths")
        if self.policy_kind not in POLICY_KINDS:
            problems.append(f"policy_kind must be one of {POLICY_KINDS} (got {self.policy_kind!r})")
        if problems:
            raise ValueError("invalid training config: " + "; ".join(problems))



def field_docs(cls) -> dict[str, str]:
    """Attribute docstrings (the string literal under each field) of a dataclass."""
    tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
    body = tree.body[0].body
    docs: dict[str, str] = {}
    for node, nxt in zip(body, body[1:]):
        if isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name) \
                and isinstance(nxt, ast.Expr) and isinstance(getattr(nxt, "value", None), ast.Constant) \
                and isinstance(nxt.value.value, str):
            docs[node.target.id] = " ".join(nxt.value.value.split())
    return docs


def _parse_bool(text: str) -> bool:
    lowered = text.strip().lower()
    if lowered in ("1", "true", "yes", "on"):
        return True
    if lowered in ("0", "false", "no", "off"):
        return False
    raise argparse.ArgumentTypeError(f"expected a boolean, got {text!r}")


def _parse_int_list(text: str) -> list[int]:
    try:
        return [int(v) for v in text.replace("[", "").replace("]", "").split(",") if v.strip()]
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"expected comma-separated integers, got {text!r}") from exc


def _parse_float_list(text: str) -> tuple[float, ...]:
    try:
        return tuple(float(v) for v in text.replace("[", "").replace("]", "").split(",") if v.strip())
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from exc


def _type_of(cls, name: str):
    hints = typing.get_type_hints(cls)
    t = hints[name]
    if t is bool:
        return _parse_bool
    if t in (int, float, str):
        return t
    if t is list:
        return _parse_int_list
    if t == tuple[float, ...]:
        return _parse_float_list
    raise TypeError(f"no command-line parser for {cls.__name__}.{name}: {t}")


def _nested_fields(cls) -> dict[str, type]:
    """Fields of cls that are dataclasses themselves (the model, a grid), by name."""
    hints = typing.get_type_hints(cls)
    return {f.name: hints[f.name] for f in dataclasses.fields(cls) if dataclasses.is_dataclass(hints[f.name])}


def add_config_arguments(parser: argparse.ArgumentParser, cls=None) -> None:
    """One --NAME option per field of the config dataclass cls (TrainConfig by default) and
    --SECTION.NAME per field of its nested sections (--model.r_min_m); default None so
    only what the user gives overrides the YAML."""
    cls = cls or TrainConfig
    nested = _nested_fields(cls)
    group = parser.add_argument_group(f"{cls.__name__} (overrides the --config YAML)")
    defaults = cls()
    docs = field_docs(cls)
    for f in dataclasses.fields(cls):
        if f.name in nested:
            continue
        group.add_argument(f"--{f.name}", type=_type_of(cls, f.name), default=None,
                           metavar=f.name.upper(),
                           help=f"{docs.get(f.name, '')} (default: {getattr(defaults, f.name)})")
    for section, section_cls in nested.items():
        sgroup = parser.add_argument_group(f"{section}: {docs.get(section, section_cls.__name__)} "
                                           f"(overrides the YAML's {section}: section)")
        section_defaults = section_cls()
        section_docs = field_docs(section_cls)
        for f in dataclasses.fields(section_cls):
            sgroup.add_argument(f"--{section}.{f.name}", dest=f"{section}.{f.name}",
                                type=_type_of(section_cls, f.name), default=None, metavar=f.name.upper(),
                                help=f"{section_docs.get(f.name, '')} (default: {getattr(section_defaults, f.name)})")


def load_yaml(path: str | Path) -> dict:
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"config file not found: {path}")
    data = yaml.safe_load(path.read_text()) or {}
    if not isinstance(data, dict):
        raise ValueError(f"{path}: expected a mapping of config fields")
    return data


def merge_overrides(base: dict, args: argparse.Namespace, cls=None) -> dict:
    cls = cls or TrainConfig
    merged = dict(base)
    nested = _nested_fields(cls)
    sections = {name: dict(merged.get(name) or {}) for name in nested}
    top = {f.name for f in dataclasses.fields(cls)}
    for key, value in vars(args).items():
        if value is None:
            continue
        section, _, name = key.partition(".")
        if name and section in sections:
            sections[section][name] = value
        elif key in top and key not in nested:
            merged[key] = value
    merged.update(sections)
    return merged


def dump_yaml(config, path: Path) -> None:
    path.write_text(yaml.safe_dump(config.to_dict(), sort_keys=False))


def resolve_run(parser: argparse.ArgumentParser, args: argparse.Namespace, cls, checkpoint: str = "checkpoint.pt"):
    """(run folder, config) of a resumable run command: --resume RUN takes the folder's own
    config.yaml (command-line fields on top), --out RUN starts a new run from --config and
    refuses a folder that already holds one. Raises ValueError or FileNotFoundError."""
    if args.resume:
        out_dir = args.resume
        if not (out_dir / checkpoint).exists():
            parser.error(f"{out_dir} has no {checkpoint} to resume from")
        base = load_yaml(out_dir / "config.yaml")
    else:
        if args.out is None:
            parser.error("--out RUN_FOLDER is required (or --resume RUN_FOLDER)")
        out_dir = args.out
        if (out_dir / checkpoint).exists():
            parser.error(f"{out_dir} already holds a run; use --resume {out_dir} or another --out")
        base = load_yaml(args.config) if args.config else {}
    return out_dir, cls.from_dict(merge_overrides(base, args, cls))
