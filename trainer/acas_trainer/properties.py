"""Safety properties of a policy over boxes of states, read from YAML (config/properties/).

A property is a box in the state's raw units (range m, angles in degrees, speeds m/s), the
modes in force it is claimed for (coherent policies; the previous advisory and last sense),
and a claim on the decision rule's output:

    advisory_in: [COC]                       the advisory is one of these
    advisory_not_in: [RIGHT_10, RIGHT_20]    the advisory is none of these
    q_difference: {a: COC, b: STRAIGHT, at_least: 0.0}    Q(a) - Q(b) >= at_least
    q_at_least: {a: COC, value: -0.5}        Q(a) >= value
    q_not_lowest: COC                        Q(COC) is not the lowest of the six (ACAS Xu phi2)

Q is what `Advisor.q_values` returns (the policy's values arranged for the mode in force,
with the coherence rewards and the COC margin), and the advisory is its argmax: exactly what
the advisory node publishes inside the modelled range.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from acas_dqn_ros.core.network import closest_approach_bounds, denormalize_states, normalize_states
import yaml
from acas_dqn_ros.core.actions import ACTION_NAMES, NUM_ACTIONS, PSI, STATE_DIM, THETA
from acas_dqn_ros.core.advisor import MODE_NAMES, NUM_MODES, Advisor, mode_by_name
from acas_dqn_ros.core.export import layer_arrays

from .verify import Case, ReluNetwork

BOX_KEYS = ("range_m", "theta_deg", "psi_deg", "v_own_mps", "v_int_mps")
"""Box fields in the file, in the state's order; angles in degrees (the state uses radians)."""
VERTICAL_BOX_KEYS = ("tau_s", "h_m", "vz_own_mps", "vz_int_mps")
"""Vertical box fields (altitude-aware policies): tau (s) directly, or the relative altitude
(intruder minus ownship, m) and both vertical rates (m/s, up), whose tau interval is what the
network sees. A property without them is about co-altitude traffic (tau 0)."""
ANGLE_DIMS = (THETA, PSI)
CLAIM_KINDS = ("advisory_in", "advisory_not_in", "q_difference", "q_at_least", "q_not_lowest")


def _action(name) -> int:
    try:
        return ACTION_NAMES.index(str(name).upper())
    except ValueError:
        raise ValueError(f"unknown advisory {name!r}; expected one of {', '.join(ACTION_NAMES)}") from None


@dataclass
class Property:
    name: str
    description: str
    box: dict[str, tuple[float, float]]
    claim: dict
    modes: list[str] | None = None  # None: every mode (coherent policies)
    adapted_from: str = ""
    source: str = ""

    # ------------------------------------------------------------------ claim
    @property
    def claim_kind(self) -> str:
        return next(iter(self.claim))

    def claim_text(self) -> str:
        kind, arg = self.claim_kind, self.claim[self.claim_kind]
        if kind == "advisory_in":
            return "advisory in {" + ", ".join(arg) + "}"
        if kind == "advisory_not_in":
            return "advisory not in {" + ", ".join(arg) + "}"
        if kind == "q_difference":
            return f"Q({arg['a']}) - Q({arg['b']}) >= {arg['at_least']:g}"
        if kind == "q_not_lowest":
            return f"Q({arg}) not the lowest"
        return f"Q({arg['a']}) >= {arg['value']:g}"

    def violating_advisories(self) -> list[int]:
        kind, arg = self.claim_kind, self.claim[self.claim_kind]
        if kind == "advisory_in":
            allowed = {_action(a) for a in arg}
            return [a for a in range(NUM_ACTIONS) if a not in allowed]
        if kind == "advisory_not_in":
            return sorted({_action(a) for a in arg})
        return []

    def violated(self, codes: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Ground truth on concrete points: which (advisory, Q) pairs break the claim."""
        kind, arg = self.claim_kind, self.claim[self.claim_kind]
        if kind in ("advisory_in", "advisory_not_in"):
            return np.isin(codes, self.violating_advisories())
        if kind == "q_difference":
            return q[:, _action(arg["a"])] - q[:, _action(arg["b"])] < float(arg["at_least"])
        if kind == "q_not_lowest":
            return q[:, _action(arg)] <= q.min(axis=1)
        return q[:, _action(arg["a"])] < float(arg["value"])

    def cases(self, q_matrix: np.ndarray, q_offset: np.ndarray) -> list[Case]:
        """The violation as cases on the policy outputs y, with Q = q_matrix y + q_offset."""
        kind, arg = self.claim_kind, self.claim[self.claim_kind]
        if kind in ("advisory_in", "advisory_not_in"):
            out = []
            for a in self.violating_advisories():
                others = [b for b in range(NUM_ACTIONS) if b != a]
                out.append(Case(q_matrix[[a] * len(others)] - q_matrix[others],
                                q_offset[[a] * len(others)] - q_offset[others], f"{ACTION_NAMES[a]} wins"))
            return out
        if kind == "q_difference":
            a, b, m = _action(arg["a"]), _action(arg["b"]), float(arg["at_least"])
            return [Case(-(q_matrix[[a]] - q_matrix[[b]]), np.array([m - (q_offset[a] - q_offset[b])]),
                         f"Q({arg['a']}) - Q({arg['b']}) < {m:g}")]
        if kind == "q_not_lowest":
            a = _action(arg)
            others = [b for b in range(NUM_ACTIONS) if b != a]
            return [Case(q_matrix[others] - q_matrix[[a] * len(others)],
                         q_offset[others] - q_offset[[a] * len(others)], f"Q({arg}) lowest")]
        a, v = _action(arg["a"]), float(arg["value"])
        return [Case(-q_matrix[[a]], np.array([v - q_offset[a]]), f"Q({arg['a']}) < {v:g}")]

    # -------------------------------------------------------------------- box
    @property
    def has_vertical_box(self) -> bool:
        return any(k in self.box for k in VERTICAL_BOX_KEYS)

    def tau_interval(self, threshold_m: float) -> tuple[float, float]:
        """[lowest, highest] tau (s) over the box (inf: never vertically close), by
        core.vertical's definition: from tau_s, or from h_m and both rates, or (0, 0)."""
        if "tau_s" in self.box:
            return self.box["tau_s"]
        if not any(k in self.box for k in ("h_m", "vz_own_mps", "vz_int_mps")):
            return 0.0, 0.0
        from acas_dqn_ros.core.vertical import vertical_tau_interval_s

        return vertical_tau_interval_s(self.box.get("h_m", (0.0, 0.0)), self.box.get("vz_own_mps", (0.0, 0.0)),
                                       self.box.get("vz_int_mps", (0.0, 0.0)), threshold_m)

    def raw_boxes(self, low: np.ndarray, high: np.ndarray, tau: tuple[float, float] | None = None
                  ) -> list[tuple[np.ndarray, np.ndarray]]:
        """The box in SI state units (angles in rad), split where an angle interval wraps
        through +-180 deg. `low`/`high` are the model's state bounds (missing fields span them);
        for an altitude-aware policy (six bounds) the sixth is tau, given as `tau` (default:
        the box's own tau_s, or 0)."""
        pieces = [[]]
        for d, key in enumerate(BOX_KEYS):
            if key in self.box:
                lo, hi = self.box[key]
            elif d in ANGLE_DIMS:
                lo, hi = -180.0, 180.0
            else:
                lo, hi = low[d], high[d]
            intervals = [(lo, hi)]
            if d in ANGLE_DIMS:
                if hi - lo >= 360.0:
                    intervals = [(-180.0, 180.0)]
                else:
                    shift = 360.0 * np.floor((lo + 180.0) / 360.0)  # move lo into [-180, 180)
                    lo, hi = lo - shift, hi - shift
                    intervals = [(lo, min(hi, 180.0))] + ([(-180.0, hi - 360.0)] if hi > 180.0 else [])
                intervals = [(np.deg2rad(a), np.deg2rad(b)) for a, b in intervals]
            else:
                if lo < low[d] - 1e-9 or hi > high[d] + 1e-9:
                    raise ValueError(f"property {self.name}: {key} [{lo:g}, {hi:g}] leaves the model's range "
                                     f"[{low[d]:g}, {high[d]:g}]")
            pieces = [p + [iv] for p in pieces for iv in intervals]
        if len(low) > STATE_DIM:
            lo, hi = tau if tau is not None else self.box.get("tau_s", (0.0, 0.0))
            if lo < low[STATE_DIM] - 1e-9 or hi > high[STATE_DIM] + 1e-9:
                raise ValueError(f"property {self.name}: tau [{lo:g}, {hi:g}] s leaves the policy's "
                                 f"[{low[STATE_DIM]:g}, {high[STATE_DIM]:g}] s")
            pieces = [p + [(lo, hi)] for p in pieces]
        return [(np.array([iv[0] for iv in p]), np.array([iv[1] for iv in p])) for p in pieces]

    def mode_codes(self, kind: str) -> list[int]:
        if kind != "coherent":
            return [0]  # memoryless: the mode changes nothing
        if self.modes is None:
            return list(range(NUM_MODES))
        return [mode_by_name(m) for m in self.modes]


def _check(prop: dict, source: str) -> Property:
    where = f"{source}: property {prop.get('name', '?')!r}"
    unknown = set(prop) - {"name", "description", "box", "claim", "modes", "adapted_from"}
    if unknown:
        raise ValueError(f"{where}: unknown field(s) {', '.join(sorted(unknown))}")
    for key in ("name", "box", "claim"):
        if key not in prop:
            raise ValueError(f"{where}: missing field {key!r}")
    box = {}
    for key, value in (prop["box"] or {}).items():
        if key not in BOX_KEYS + VERTICAL_BOX_KEYS:
            raise ValueError(f"{where}: unknown box field {key!r}; expected {', '.join(BOX_KEYS + VERTICAL_BOX_KEYS)}")
        if not (isinstance(value, (list, tuple)) and len(value) == 2 and float(value[0]) <= float(value[1])):
            raise ValueError(f"{where}: box field {key} must be [low, high] with low <= high, got {value!r}")
        box[key] = (float(value[0]), float(value[1]))
    claim = prop["claim"]
    if not (isinstance(claim, dict) and len(claim) == 1 and next(iter(claim)) in CLAIM_KINDS):
        raise ValueError(f"{where}: claim must be one of {', '.join(CLAIM_KINDS)}, got {claim!r}")
    kind, arg = next(iter(claim.items()))
    if kind in ("advisory_in", "advisory_not_in"):
        [_action(a) for a in arg]
    elif kind == "q_difference":
        _action(arg["a"]), _action(arg["b"]), float(arg["at_least"])
    elif kind == "q_not_lowest":
        _action(arg)
    else:
        _action(arg["a"]), float(arg["value"])
    modes = prop.get("modes")
    if modes is not None:
        modes = [str(m) for m in modes]
        [mode_by_name(m) for m in modes]
    return Property(str(prop["name"]), str(prop.get("description", "")).strip(), box, claim, modes,
                    str(prop.get("adapted_from", "")).strip(), source)


def load_properties(paths: list[str | Path]) -> list[Property]:
    out, seen = [], set()
    for path in paths:
        path = Path(path)
        try:
            data = yaml.safe_load(path.read_text()) or {}
        except yaml.YAMLError as exc:
            raise ValueError(f"{path}: not valid YAML: {exc}") from None
        if not isinstance(data, dict) or not isinstance(data.get("properties"), list):
            raise ValueError(f"{path}: expected a mapping with a 'properties' list")
        for prop in data["properties"]:
            p = _check(prop, str(path))
            if p.name in seen:
                raise ValueError(f"{path}: property {p.name!r} defined twice")
            seen.add(p.name)
            out.append(p)
    return out


def default_property_files() -> list[Path]:
    """config/properties/*.yaml of the repository, the quick set left out."""
    root = Path(__file__).resolve().parents[2] / "config" / "properties"
    return sorted(p for p in root.glob("*.yaml") if p.stem != "quick")


# ------------------------------------------------------------------ the policy side
@dataclass
class VerifiablePolicy:
    """A network policy with its decision rule, as the verifier sees it."""

    advisor: Advisor
    network: ReluNetwork = field(init=False)
    state_mean: np.ndarray = field(init=False)
    state_range: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        net = getattr(self.advisor.policy, "network", None)
        if net is None:
            raise ValueError(f"{self.advisor.name}: only network policies can be verified (a score table is "
                             f"already exact: read it)")
        layers = layer_arrays(net)
        self.network = ReluNetwork([w for w, _ in layers], [b for _, b in layers])
        self.state_mean = net.state_mean.double().numpy()
        self.state_range = net.state_range.double().numpy()
        self.closest_approach = bool(getattr(net, "closest_approach", False))
        self.mirror_fold = getattr(net, "mirror_fold", None)
        """A network folded by the miss (core.network): its MLP answers the states whose
        straight-line miss is >= 0, the rest through their mirror image (`branches`)."""
        self.output_mirror = None if self.mirror_fold is None else np.asarray(net.output_mirror, dtype=np.int64)

    def branches(self, mode: int, raw_lo: np.ndarray, raw_hi: np.ndarray) -> list["Branch"]:
        """The plain MLP problems whose proofs together prove a claim over the raw box in mode:
        the box itself, and for a folded network also its mirror image (bearing and relative
        heading negated), where the MLP answers the box's states of negative miss with its
        outputs mirrored (Q = matrix @ P y + offset, P the outputs' mirror). Each keeps to the
        states of its side (`Branch.meets`): the MLP never answers the other side there."""
        q_matrix, q_offset = self.q_map(mode)
        direct = Branch(self, raw_lo, raw_hi, q_matrix, q_offset, mirrored=False)
        if self.mirror_fold is None:
            return [direct]
        lo, hi = mirror_box(raw_lo, raw_hi)
        return [direct, Branch(self, lo, hi, q_matrix @ self.output_mirror_matrix(), q_offset, mirrored=True)]

    def output_mirror_matrix(self) -> np.ndarray:
        """P with (P y)[i] = y[output_mirror[i]]: a folded network's outputs of a state from its
        mirror image's."""
        permutation = np.zeros((len(self.output_mirror), len(self.output_mirror)))
        permutation[np.arange(len(self.output_mirror)), self.output_mirror] = 1.0
        return permutation

    def lift(self, x_lo: np.ndarray, x_hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The box of the MLP's input over a box of normalized inputs: itself, and for a network
        that reads the closest-approach inputs their bounds over it beside it
        (core.network.closest_approach_bounds)."""
        if not self.closest_approach:
            return x_lo, x_hi
        a, b = self.to_raw(x_lo), self.to_raw(x_hi)
        f_lo, f_hi = closest_approach_bounds(np.minimum(a, b), np.maximum(a, b))
        return np.concatenate([x_lo, f_lo]), np.concatenate([x_hi, f_hi])

    @property
    def kind(self) -> str:
        return self.advisor.space.kind

    def q_map(self, mode: int) -> tuple[np.ndarray, np.ndarray]:
        """Q(s, mode, .) = matrix @ y + offset with y the network's outputs, the decision rule's
        online costs (COC margin, reversal margin) included."""
        matrix, offset = self.advisor.space.q_map(mode)
        return matrix, offset + self.advisor.margin_in(mode)

    def to_raw(self, x_norm: np.ndarray) -> np.ndarray:
        return denormalize_states(np.asarray(x_norm), self.state_mean, self.state_range)

    def to_norm(self, raw: np.ndarray) -> np.ndarray:
        return normalize_states(np.asarray(raw), self.state_mean, self.state_range)

    @property
    def input_dim(self) -> int:
        return len(self.state_mean)

    def decide(self, raw_states: np.ndarray, mode: int) -> tuple[np.ndarray, np.ndarray]:
        """The decision rule on raw inputs: the five states, and tau (s) as a sixth column for
        an altitude-aware policy."""
        raw = np.asarray(raw_states).reshape(-1, self.input_dim)
        tau = raw[:, STATE_DIM] if self.input_dim > STATE_DIM else None
        codes, _, q = self.advisor.decide(raw[:, :STATE_DIM], mode, tau)
        return codes, q


def mirror_box(raw_lo: np.ndarray, raw_hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The mirror image of a raw box: its bearing and relative heading intervals negated."""
    lo, hi = np.array(raw_lo, dtype=np.float64), np.array(raw_hi, dtype=np.float64)
    for i in (THETA, PSI):
        lo[i], hi[i] = -raw_hi[i], -raw_lo[i]
    return lo, hi


@dataclass
class Branch:
    """One plain MLP problem of a claim (VerifiablePolicy.branches): the raw box its inputs
    range over, the linear map from the MLP's outputs to Q, and for a folded network which side
    it answers (mirrored: the mirror images of the states whose miss is negative)."""

    policy: VerifiablePolicy
    raw_lo: np.ndarray
    raw_hi: np.ndarray
    q_matrix: np.ndarray
    q_offset: np.ndarray
    mirrored: bool

    def to_state(self, x_norm: np.ndarray) -> np.ndarray:
        """The real states (raw) of the MLP's normalized inputs in this branch."""
        raw = np.array(self.policy.to_raw(np.atleast_2d(x_norm)), dtype=np.float64)
        if self.mirrored:
            raw[:, THETA] *= -1.0
            raw[:, PSI] *= -1.0
        return raw

    def meets(self, x_lo: np.ndarray, x_hi: np.ndarray) -> bool:
        """Whether a box of normalized inputs may hold an input the MLP answers in this branch:
        for a folded network, one of miss >= 0 (by core.network.closest_approach_bounds, sound)."""
        if self.policy.mirror_fold is None:
            return True
        a, b = self.policy.to_raw(x_lo), self.policy.to_raw(x_hi)
        miss_lo, miss_hi = closest_approach_bounds(np.minimum(a, b), np.maximum(a, b))
        return bool(miss_hi[1] >= 0.0)


def policy_bounds(policy: VerifiablePolicy) -> tuple[np.ndarray, np.ndarray]:
    """The raw input box of a policy: the model's state box, and tau over [0, tau_max_s] for an
    altitude-aware one."""
    from acas_dqn_ros.core.model import EncounterModel

    model = EncounterModel(policy.advisor.model_config)
    if policy.input_dim == STATE_DIM:
        return model.state_low, model.state_high
    return np.append(model.state_low, 0.0), np.append(model.state_high, model.config.tau_max_s)


def mode_label(policy: VerifiablePolicy, mode: int) -> str:
    return MODE_NAMES[mode] if policy.kind == "coherent" else "-"
