"""Policies over the MDP state: the network, the clear-of-conflict reference, the shipped files.

Every policy maps states (N, 5) in raw SI units to its outputs (`values`), described by its
`output_space`; the decision rule (modes, costs, margin, fusion, range gate) is
`core.advisor.Advisor`, the one every caller uses.
"""
from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import numpy as np
import torch

from .actions import COC, NUM_ACTIONS, STATE_DIM, V_INT, V_OWN
from .advisor import OutputSpace, output_space, output_space_from_metadata
from .weights_file import WeightsFileError, load_weights, model_config_of
from .config import EncounterModelConfig
from .shipped import (  # noqa: F401  (re-exported: the names of the shipped policies)
    ENVELOPE_BANDS,
    POLICY_TYPES,
    POLICY_VARIANTS,
    SHIPPED_TABLES,
    SHIPPED_WEIGHTS,
    _weights_dir,
    default_table_path,
    default_weights_path,
)
from .network import QNetwork, closest_approach_inputs, mirror_fold_rows, mirror_states, normalize_states
from .vertical import policy_tau_one_s, policy_tau_s


def recorded_reversal_margin(metadata: dict, space: OutputSpace, source: str) -> float | None:
    """The reversal margin a weights file records with its network (decision_rule), or None;
    WeightsFileError for one that is not a number >= 0, or not 0 for a memoryless policy."""
    rule = metadata.get("decision_rule")
    if rule is None:
        return None
    if not isinstance(rule, dict):
        raise WeightsFileError(f"{source}: decision_rule must be a mapping (got {rule!r})")
    if rule.get("reversal_margin") is None:
        return None
    margin = rule["reversal_margin"]
    if isinstance(margin, bool) or not isinstance(margin, (int, float)) or not 0.0 <= float(margin) < float("inf"):
        raise WeightsFileError(f"{source}: decision_rule.reversal_margin must be a number >= 0 (got {margin!r})")
    if margin and space.kind != "coherent":
        raise WeightsFileError(f"{source}: decision_rule.reversal_margin {margin:g} recorded for a {space.kind} "
                               "policy, which has no advisory mode to reverse against")
    return float(margin)


class QNetworkPolicy:
    """A trained network used as a policy (CPU, float32, no autograd).

    `values(states)` are its outputs G(s, .): one per advisory (memoryless, the paper) or one
    per next mode (coherent); `core.advisor.Advisor` turns them into advisories."""

    def __init__(self, network: QNetwork, model_config: EncounterModelConfig, name: str = "dqn",
                 metadata: dict | None = None, space: OutputSpace | None = None):
        self.network = network.eval()
        self._numpy_layers = None
        self.model_config = model_config
        self.name = name
        self.metadata = metadata or {}
        self.output_space = space or output_space("memoryless")
        if self.output_space.n_outputs != network.n_policy_outputs:
            raise WeightsFileError(f"{name}: network has {network.n_policy_outputs} outputs per kind, a "
                                   f"{self.output_space.kind} policy needs {self.output_space.n_outputs}")
        if network.mirror_fold is not None and list(network.output_mirror) != list(self.output_space.mirror):
            raise WeightsFileError(f"{name}: the network's output mirror {list(network.output_mirror)} is not the "
                                   f"mirror of a {self.output_space.kind} policy's outputs "
                                   f"{list(self.output_space.mirror)}")
        self._output_permutation = None if network.mirror_fold is None else np.asarray(network.output_mirror)
        self.default_reversal_margin = recorded_reversal_margin(self.metadata, self.output_space, name)
        """The decision rule's reversal margin chosen with this network (its weights file's
        decision_rule), or None: core.advisor.policy_reversal_margin."""
        self.kind_belief = None
        """For a network of the intruder's two kinds (straight, turning): the belief over the
        kind (core.kind_belief) whose share mixes them per intruder; else None."""
        if network.n_kinds == 2:  # (the network checked its prior is in (0, 1))
            from .kind_belief import KindBelief, KindBeliefConfig

            self.kind_belief = KindBelief(model_config, KindBeliefConfig(prior_straight=network.kind_prior))

    @classmethod
    def from_file(cls, path: str | os.PathLike, name: str | None = None) -> "QNetworkPolicy":
        network, meta = load_weights(path)
        try:
            space = output_space_from_metadata(meta.get("outputs"), str(path))
        except ValueError as exc:
            raise WeightsFileError(str(exc)) from exc
        return cls(network, model_config_of(meta), name or Path(path).stem, meta, space)

    @property
    def vertical(self) -> bool:
        """An altitude-aware policy: tau_s is its sixth input."""
        return self.model_config.vertical

    def _mix(self, outputs: np.ndarray, kind_share) -> np.ndarray:
        """A network of two kinds' outputs (N, 2K) mixed per row: share * straight + (1 -
        share) * turning (share None: the prior)."""
        if self.network.n_kinds == 1:
            return outputs
        from .kind_belief import mix_kinds

        k = self.output_space.n_outputs
        share = self.network.kind_prior if kind_share is None else np.asarray(kind_share, dtype=np.float64)[:, None]
        return mix_kinds(outputs[:, :k], outputs[:, k:], share)

    def values(self, states: np.ndarray, tau_s=None, kind_share=None) -> np.ndarray:
        """Outputs (N, n_outputs) of horizontal states (N, 5), and of tau (N,) or a scalar (s)
        for a 3-D policy (None: co-altitude, tau 0); a 2-D policy ignores tau. kind_share
        (N,): a network of two kinds' belief per row that the intruder flies straight (None:
        the prior); other networks ignore it."""
        states = np.asarray(states).reshape(-1, STATE_DIM)
        if self.network.input_dim > STATE_DIM:
            x = np.empty((len(states), STATE_DIM + 1), dtype=np.float32)
            x[:, :STATE_DIM] = states
            x[:, STATE_DIM] = policy_tau_s(0.0 if tau_s is None else tau_s, self.model_config.tau_max_s)
        else:
            x = states.astype(np.float32)
        mirrored = None
        if self._output_permutation is not None:  # the miss fold: the MLP answers one side
            mirrored = mirror_fold_rows(states)  # (decided on the float64 states; negation is exact)
            mirror_states(x, mirrored)
        if x.shape[0] <= SMALL_BATCH:
            return self._unfold(self._mix(self._small_batch_values(x), kind_share), mirrored)
        out = np.empty((x.shape[0], self.network.n_outputs))
        x = torch.as_tensor(x)
        with torch.inference_mode():
            # in slices whose activations stay in cache: 50,000 states at once take 110 ms
            # here, in slices of 4,096 59 ms, the same values (each row's sums do not depend
            # on the other rows)
            for lo in range(0, x.shape[0], LARGE_BATCH_SLICE):
                out[lo:lo + LARGE_BATCH_SLICE] = self.network.side_forward(x[lo:lo + LARGE_BATCH_SLICE]).numpy()
        return self._unfold(self._mix(out, kind_share), mirrored)

    def _unfold(self, outputs: np.ndarray, mirrored: np.ndarray | None) -> np.ndarray:
        """A folded network's outputs (one kind's, or mixed: the mirror commutes with the mix)
        on its side back on the states' own side: the mirrored rows' outputs mirrored (in place)."""
        if mirrored is not None and mirrored.any():
            outputs[mirrored] = outputs[mirrored][:, self._output_permutation]
        return outputs

    def values_of_rows(self, rows: list[list[float]], taus: list[float] | None = None,
                       kind_shares: list[float] | None = None) -> np.ndarray:
        """`values` of a few states given as Python rows [range, theta, psi, v_own, v_int] and
        their tau (None: co-altitude), the one array built straight from them (an advisory
        cycle's path); the same outputs."""
        mirrored = None
        if self._output_permutation is not None:
            horizontal = np.array(rows, dtype=np.float64).reshape(-1, STATE_DIM)
            mirrored = mirror_fold_rows(horizontal)
            rows = mirror_states(horizontal, mirrored).tolist()
        if self.network.input_dim > STATE_DIM:
            tau_max = self.model_config.tau_max_s
            if taus is None:
                x = [[*row, 0.0] for row in rows]
            else:
                x = [[*row, policy_tau_one_s(t, tau_max)] for row, t in zip(rows, taus)]
        else:
            x = rows
        outputs = self._small_batch_values(np.array(x, dtype=np.float32).reshape(-1, self.network.input_dim))
        return self._unfold(self._mix(outputs, kind_shares), mirrored)

    def _small_batch_values(self, x: np.ndarray) -> np.ndarray:
        """The network's forward pass in numpy for the few states of an advisory cycle, in
        float32 as torch's (normalization included), with the weights read once and stored
        transposed: torch's per-operator dispatch costs more than the arithmetic there (20
        states: 0.13 ms here against 0.35 ms), and float32 weights are half the memory a cycle
        after an idle period reads back into the caches. The same values as the torch pass to
        float32 rounding (tested). A periodic encoding is the plain MLP's first layer here
        (QNetwork.relu_mlp_layers), the closest-approach inputs computed beside the normalized
        ones; every kind's outputs come out (a folded network's on its side)."""
        if self._numpy_layers is None:
            with torch.no_grad():
                layers = self.network.relu_mlp_layers(keep_kinds=True)
                self._numpy_layers = ([np.ascontiguousarray(w.T, dtype=np.float32) for w, _ in layers],
                                      [b.astype(np.float32) for _, b in layers],
                                      self.network.state_mean.numpy().astype(np.float32),
                                      self.network.state_range.numpy().astype(np.float32))
        weights_t, biases, mean, scale = self._numpy_layers
        x = np.asarray(x, dtype=np.float32)
        h = normalize_states(x, mean, scale)
        if self.network.closest_approach:
            h = np.concatenate([h, closest_approach_inputs(x)], axis=1)
        for w_t, b in zip(weights_t[:-1], biases[:-1]):
            h = h @ w_t
            h += b
            np.maximum(h, 0.0, out=h)
        return (h @ weights_t[-1] + biases[-1]).astype(np.float64)


class CocPolicy:
    """Unequipped reference: clear-of-conflict throughout."""

    name = "COC"

    def __init__(self, model_config: EncounterModelConfig | None = None):
        self.model_config = model_config or EncounterModelConfig()
        self.output_space = output_space("memoryless")

    vertical = False

    def values(self, states: np.ndarray, tau_s=None) -> np.ndarray:
        q = np.zeros((np.asarray(states).reshape(-1, STATE_DIM).shape[0], NUM_ACTIONS))
        q[:, COC] = 1.0
        return q


BAND_SHARED_FIELDS = ("dt_s", "gravity_mps2", "tau_max_s", "vertical_threshold_m", "nmac_m", "nmac_vertical_m",
                      "r_min_m")
"""Fields every band of a BandedPolicy must share: one period, one NMAC. The ownship's speed
envelope may differ between bands (the banded envelope is their union; each band answers an
ownship outside its own as its edge)."""


class BandedPolicy:
    """Policies side by side, each answering the intruders in its own speed band (its model's
    intruder_speed_min_mps..intruder_speed_max_mps), as ACAS Xu indexes its logic by discrete
    inputs: an intruder goes to the band whose range holds its ground speed (a speed on a
    boundary to the main policy, the first given, else to the slower band), and its values
    are that band's. The bands share the output
    space, the costs, the period and the NMAC, so the Advisor fuses values of intruders of
    different bands as it fuses those of one policy. The envelope (model_config) is the bands'
    union, the ownship's speeds too: a band answers an ownship outside its own speeds as its
    edge (the shipped drone band's network 10-20 m/s, its tables 8-30)."""

    def __init__(self, bands: list, name: str | None = None):
        if not bands:
            raise WeightsFileError("a banded policy needs at least one band")
        main = bands[0]
        bands = sorted(bands, key=lambda p: p.model_config.intruder_speed_min_mps)
        self._main = bands.index(main)
        self._main_range = main.model_config.intruder_speed_range_mps
        first = bands[0]
        problems = []
        for band in bands[1:]:
            if band.output_space.metadata() != first.output_space.metadata():
                problems.append(f"{band.name}: outputs or costs differ from {first.name}'s")
            if bool(getattr(band, "vertical", False)) != bool(getattr(first, "vertical", False)):
                problems.append(f"{band.name}: altitude-aware and 2-D bands cannot be mixed")
            for field in BAND_SHARED_FIELDS:
                if getattr(band.model_config, field) != getattr(first.model_config, field):
                    problems.append(f"{band.name}: {field} {getattr(band.model_config, field)} differs from "
                                    f"{first.name}'s {getattr(first.model_config, field)}")
        for lower, upper in zip(bands, bands[1:]):
            if upper.model_config.intruder_speed_min_mps != lower.model_config.intruder_speed_max_mps:
                problems.append(f"intruder speed bands must meet: {lower.name} ends at "
                                f"{lower.model_config.intruder_speed_max_mps:g} m/s, {upper.name} starts at "
                                f"{upper.model_config.intruder_speed_min_mps:g} m/s")
        if problems:
            raise WeightsFileError("policy bands do not fit together: " + "; ".join(problems))
        self.bands = bands
        self.name = name or "+".join(p.name for p in bands)
        self.output_space = first.output_space
        self.model_config = dataclasses.replace(
            first.model_config, intruder_speed_max_mps=bands[-1].model_config.intruder_speed_max_mps,
            own_speed_min_mps=min(p.model_config.own_speed_min_mps for p in bands),
            own_speed_max_mps=max(p.model_config.own_speed_max_mps for p in bands),
            intruder_vertical_rate_max_mps=max(p.model_config.intruder_vertical_rate_max_mps for p in bands),
            range_max_m=max(p.model_config.range_max_m for p in bands))
        self._upper_mps = np.array([p.model_config.intruder_speed_max_mps for p in bands])
        self._upper_list_mps = self._upper_mps.tolist()
        self.band_range_max_m = np.array([p.model_config.range_max_m for p in bands])
        """The modelled range of each band (m): beyond it an intruder of that band is no threat."""
        self.default_reversal_margin = getattr(main, "default_reversal_margin", None)
        """The main band's recorded reversal margin (charged against its intruders, Advisor)."""
        self.kind_belief = getattr(main, "kind_belief", None)
        """The main band's belief over the intruder's kind (its values mix the kinds per
        intruder); the other bands answer at their own fixed share."""
        if any(getattr(p, "kind_belief", None) is not None for p in bands if p is not main):
            raise WeightsFileError("only the main band may be a policy over the intruder's kind")
        self.metadata = {"bands": [{"name": p.name, "intruder_speed_mps": list(p.model_config.intruder_speed_range_mps),
                                    "own_speed_mps": list(p.model_config.own_speed_range_mps),
                                    "range_max_m": p.model_config.range_max_m} for p in bands]}

    @property
    def vertical(self) -> bool:
        return bool(getattr(self.bands[0], "vertical", False))

    @property
    def main_band(self) -> int:
        """The index in `bands` of the main policy (the first given)."""
        return self._main

    def band_index(self, v_int_mps: np.ndarray) -> np.ndarray:
        """The band of each intruder speed (beyond the envelope: the nearest band)."""
        v = np.asarray(v_int_mps, dtype=np.float64)
        v = np.where(np.isnan(v), 0.0, v)  # (np.nan_to_num costs ten times more in a cycle)
        index = np.minimum(np.searchsorted(self._upper_mps, v, side="left"), len(self.bands) - 1)
        lo, hi = self._main_range
        return np.where((v >= lo) & (v <= hi), self._main, index)

    def band_index_one(self, v_int_mps: float) -> int:
        """`band_index` of one speed, in Python (an advisory cycle's rows)."""
        if v_int_mps != v_int_mps:
            v_int_mps = 0.0
        lo, hi = self._main_range
        if lo <= v_int_mps <= hi:
            return self._main
        below = sum(upper < v_int_mps for upper in self._upper_list_mps)  # searchsorted, side left
        return min(below, len(self.bands) - 1)

    def values(self, states: np.ndarray, tau_s=None, band: np.ndarray | None = None, kind_share=None) -> np.ndarray:
        """Each intruder's values from its band's policy (band: band_index of the speeds, when
        the caller has it already); kind_share (N,): the belief the main band's kind policy
        mixes with (None: its prior)."""
        states = np.asarray(states, dtype=np.float64).reshape(-1, STATE_DIM)
        if band is None:
            band = self.band_index(states[:, V_INT])
        share = None if kind_share is None or self.kind_belief is None else np.asarray(kind_share, dtype=np.float64)
        first = int(band[0]) if len(band) else 0
        if len(band) and (band == first).all():  # one band (an advisory cycle, mostly): no row split
            return self._band_values(first, states, tau_s, share)
        out = np.empty((len(states), self.output_space.n_outputs))
        tau = None if tau_s is None else np.broadcast_to(np.asarray(tau_s, dtype=np.float64), band.shape)
        for i, policy in enumerate(self.bands):
            rows = np.flatnonzero(band == i)
            if len(rows) == 0:
                continue
            out[rows] = self._band_values(i, states[rows], None if tau is None else tau[rows],
                                          None if share is None else share[rows])
        return out

    def _band_values(self, i: int, states: np.ndarray, tau, share=None) -> np.ndarray:
        policy = self.bands[i]
        s = states.copy()
        s[:, V_INT] = np.clip(s[:, V_INT], *policy.model_config.intruder_speed_range_mps)
        s[:, V_OWN] = np.clip(s[:, V_OWN], *policy.model_config.own_speed_range_mps)
        if share is not None and i == self._main:
            return policy.values(s, tau, kind_share=share)
        return policy.values(s, tau) if self.vertical else policy.values(s)


SMALL_BATCH = 256
"""Up to this many states a QNetworkPolicy evaluates in numpy (an advisory cycle), beyond in torch."""
LARGE_BATCH_SLICE = 4096
"""Rows per torch forward pass of a large batch (the evaluator's): activations of 4,096 x 128
float32 (2 MB) stay in cache."""

TABLES_MADE_ON_DEMAND = {"coherent": "config/table/coherent.yaml", "coherent_slow": "config/table/coherent_slow.yaml",
                         "coherent_fast": "config/table/coherent_fast.yaml"}
"""Score tables not in the repository (the coherent one is 26 MB, and a re-made one would
add as much to the history each time): `./setup.sh` makes them (about 90 s here), or the
command of table_make_command. The paper's table (3 MB) is tracked."""


def table_make_command(variant: str = "coherent") -> str:
    """The command, run in the repository, that solves a variant's table and puts it where
    default_table_path looks (the installed package and the repository's weights folder)."""
    return (f"acas-solve-table --config {TABLES_MADE_ON_DEMAND.get(variant, f'config/table/{variant}.yaml')} "
            f"--out runs/table_{variant} --ship {variant}")


def missing_table_hint(path: str | os.PathLike) -> str:
    """What to tell a user whose table file is missing: for a variant's table made on
    demand, the command that makes it; else nothing."""
    name = Path(path).name
    for variant, file_name in SHIPPED_TABLES.items():
        if name == file_name and variant in TABLES_MADE_ON_DEMAND:
            return (f"; the {variant} score table is made on demand, not shipped in the repository: run "
                    f"`{table_make_command(variant)}` in the repository (about 90 s; ./setup.sh does it)")
    return ""


def envelope_band_paths(variant: str = "coherent") -> list[Path]:
    """The band tables that widen a variant's envelope (ENVELOPE_BANDS), where they are shipped."""
    return [default_table_path(band) for band in ENVELOPE_BANDS.get(variant, ())]


def default_policy_path(policy_type: str = "dqn", variant: str = "coherent") -> Path:
    if variant not in POLICY_VARIANTS:
        raise ValueError(f"unknown policy variant {variant!r}; expected one of {tuple(POLICY_VARIANTS)}")
    return default_table_path(variant) if policy_type == "table" else default_weights_path(variant)


def policy_type_of(path: str | os.PathLike) -> str:
    """'table' for a score-table file (.npz), 'dqn' for network weights (anything else)."""
    return "table" if Path(path).suffix == ".npz" else "dqn"


def with_bands(policy, band_paths, name: str | None = None):
    """policy with the band files beside it, each answering its intruder speed band
    (BandedPolicy, named name or policy's name); no band paths: policy itself."""
    if not band_paths:
        return policy
    parts = [policy] + [load_policy_file(p) for p in band_paths]
    if any(getattr(part, "kind_belief", None) is not None for part in parts[1:]):
        raise WeightsFileError("an envelope band cannot be a policy over the intruder's kind (only the main "
                               "policy can)")
    return BandedPolicy(parts, name=name or policy.name)


def with_kind_belief(policy, **changes):
    """policy with its belief over the intruder's kind re-made with these KindBeliefConfig
    fields changed (a trade study of the belief's settings: acas-eval --kind-switch-prob); the
    policy is changed in place and returned. A policy without such a belief is refused."""
    from .kind_belief import KindBelief

    belief = getattr(policy, "kind_belief", None)
    if belief is None:
        raise ValueError(f"{policy.name}: not a policy over the intruder's kind (no belief to change)")
    new = KindBelief(belief.model_config, dataclasses.replace(belief.config, **changes))
    policy.kind_belief = new
    if isinstance(policy, BandedPolicy):
        policy.bands[policy._main].kind_belief = new
    return policy


def load_policy_file(path: str | os.PathLike, policy_type: str | None = None, name: str | None = None):
    """A DQN weights file or a score-table file as a policy; raises WeightsFileError
    (TableFileError for tables) with what is wrong, a file of the other kind included."""
    if Path(path).is_dir():  # a folder of the intruder's two kinds' policies, mixed online
        return KindBeliefPolicy.from_folder(path, name=name)
    kind = policy_type_of(path)
    if policy_type is not None and policy_type in POLICY_TYPES and policy_type != kind:
        what = ".npz score table" if kind == "table" else "weights"
        raise WeightsFileError(f"{path}: the file looks like a {kind} policy file ({what}) "
                               f"but policy_type is {policy_type!r}")
    policy_type = policy_type or kind
    if policy_type == "dqn":
        return QNetworkPolicy.from_file(path, name=name)
    if policy_type == "table":
        from .table import ScoreTablePolicy
        return ScoreTablePolicy.from_file(path, name=name)
    raise ValueError(f"unknown policy type {policy_type!r}; expected one of {POLICY_TYPES}")


KIND_FOLDERS = ("kind_straight", "kind_turning")
"""The sub-folders of a policy over the intruder's kind: those of a QMDP solve over it
(acas-solve-table with straight_intruder_share: table.npz in each) or of a network distilled
from each kind's table (weights.pt)."""


class KindBeliefPolicy:
    """The intruder's two kinds' policies (tables or networks with one output space), mixed per
    intruder by the belief that it flies straight (core.kind_belief): values(states, tau,
    kind_share) = share * V_straight + (1 - share) * V_turning, the QMDP's values at that belief;
    a share None is the belief's prior (for a solve's two tables, the mixture its stored table
    holds, to quantization)."""

    def __init__(self, straight, turning, belief_config=None, name: str = "kinds+belief"):
        from .kind_belief import KindBelief, KindBeliefConfig

        if straight.output_space.metadata() != turning.output_space.metadata():
            raise WeightsFileError(f"{name}: the two kinds' policies have different outputs")
        if straight.vertical != turning.vertical:
            raise WeightsFileError(f"{name}: one kind's policy is altitude-aware, the other's is not")
        self.straight, self.turning = straight, turning
        self.model_config = turning.model_config
        self.metadata = turning.metadata
        self.output_space = turning.output_space
        self.name = name
        self.kind_belief = KindBelief(self.model_config, belief_config or KindBeliefConfig())

    @classmethod
    def from_folder(cls, folder: str | os.PathLike, belief_config=None, name: str | None = None):
        """From a folder with kind_straight/ and kind_turning/, each holding table.npz or
        weights.pt; the prior is the straight_intruder_share of the solve whose table.npz sits
        beside them, else KindBeliefConfig's, unless belief_config says otherwise."""
        from .kind_belief import KindBeliefConfig

        folder = Path(folder)
        kinds = []
        for kind in KIND_FOLDERS:
            files = [folder / kind / f for f in ("table.npz", "weights.pt") if (folder / kind / f).is_file()]
            if not files:
                raise WeightsFileError(f"{folder}: not a folder of the intruder's kinds' policies "
                                       f"({folder / kind} holds neither table.npz nor weights.pt)")
            kinds.append(load_policy_file(files[0], name=f"{folder.name}/{kind}"))
        if belief_config is None:
            belief_config = KindBeliefConfig()
            if (folder / "table.npz").is_file():
                from .table import table_file_metadata
                share = table_file_metadata(folder / "table.npz").get("solve_config", {}).get("straight_intruder_share")
                if share:
                    belief_config = KindBeliefConfig(prior_straight=float(share))
        return cls(*kinds, belief_config, name or f"{folder.name}+belief")

    @property
    def vertical(self) -> bool:
        return self.model_config.vertical

    def values(self, states: np.ndarray, tau_s=None, kind_share=None) -> np.ndarray:
        share = self.kind_belief.config.prior_straight if kind_share is None else np.asarray(kind_share)[:, None]
        from .kind_belief import mix_kinds

        return mix_kinds(self.straight.values(states, tau_s), self.turning.values(states, tau_s), share)
