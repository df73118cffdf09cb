"""The advisory node's parameters: declared with descriptors, validated, some changeable at
run time (applied only once the whole set is accepted)."""
from __future__ import annotations

from dataclasses import dataclass

from rcl_interfaces.msg import SetParametersResult

from ..common import EXECUTOR_KINDS, StartupError, declare, reject_runtime_changes
from ..core.advisor import (
    DEFAULT_COC_MARGIN,
    DEFAULT_REVERSAL_MARGIN,
    FUSION_MODES,
    INITIAL_MODE,
    MODE_NAMES,
    mode_by_name,
)
from ..core.cycle import CycleLimits
from ..core.shipped import POLICY_TYPES, POLICY_VARIANTS

RUNTIME_LIMITS = ("max_state_age_s", "max_wait_s", "coast_limit_s", "intruder_timeout_s", "proximity_range_m",
                  "proximity_vertical_m")
"""The CycleLimits fields `ros2 param set` may change (checked together: the ages keep their order)."""
RUNTIME_PARAMETERS = ("fusion_mode", "coc_margin", "reversal_margin") + RUNTIME_LIMITS
"""What `ros2 param set` may change on a running node."""


@dataclass
class AdvisoryParams:
    weights_path: str
    policy_type: str
    policy_variant: str
    envelope_bands: str
    initial_mode: int
    fusion: str
    advisory_period_s: float
    diagnostics_rate_hz: float
    executor_kind: str
    limits: CycleLimits


def declare_advisory_params(node) -> AdvisoryParams:
    """Declare every parameter but coc_margin (its default depends on the policy); a bad
    value stops the node with the parameter's name."""
    try:
        return _declare(node)
    except ValueError as exc:
        raise StartupError(f"advisory_node: {exc}") from exc


def _declare(node) -> AdvisoryParams:
    weights_path = declare(node, "weights_path", "", "policy file (.pt weights for dqn, .npz score table for "
                           "table); empty: the shipped file of policy_type", read_only=True)
    policy_type = declare(node, "policy_type", "dqn", "policy behind the advisories: dqn (the network) or "
                          "table (the score table)", read_only=True, choices=POLICY_TYPES)
    variant = declare(node, "policy_variant", "coherent", "shipped policy used when weights_path is empty: "
                      "coherent (advisory mode in the state) or paper (the paper's memoryless MDP)",
                      read_only=True, choices=tuple(POLICY_VARIANTS))
    bands = declare(node, "envelope_bands", "auto", "policy files that answer intruders outside the main policy's "
                    "speed band, each in its own band (comma-separated paths); auto: the shipped variant's band "
                    "tables (slow 0-10 and fast 20-80 m/s traffic) when weights_path is empty, none when it is "
                    "given; none: the main policy alone", read_only=True)
    initial = declare(node, "initial_mode", MODE_NAMES[INITIAL_MODE], "mode a (re)started node assumes in force "
                      "until its first advisory: " + ", ".join(MODE_NAMES), read_only=True, choices=MODE_NAMES)
    fusion = declare(node, "fusion_mode", "max_sum", "multi-intruder fusion of pairwise Q-values",
                     choices=FUSION_MODES)
    period_s = declare(node, "advisory_period_s", 0.0, "advisory period in s; 0: the policy's dt",
                       read_only=True, min_value=0.0, max_value=60.0)
    d = CycleLimits()  # the defaults; CycleLimits checks the ages' order (ValueError: the node stops saying why)
    limits = CycleLimits(
        frame_id=declare(node, "frame_id", d.frame_id, "the local ENU frame states must be in", read_only=True),
        max_state_age_s=declare(node, "max_state_age_s", d.max_state_age_s, "oldest ownship state a cycle uses; "
                                "an intruder state up to this old is 'used', s", min_value=0.0, max_value=60.0),
        coast_limit_s=declare(node, "coast_limit_s", d.coast_limit_s, "oldest intruder state still dead-reckoned "
                              "into the decision ('coasting'); older, the track is not used, s",
                              min_value=0.0, max_value=60.0),
        max_wait_s=declare(node, "max_wait_s", d.max_wait_s, "how long a cycle waits for its completing states, s",
                           min_value=0.0, max_value=10.0),
        intruder_timeout_s=declare(node, "intruder_timeout_s", d.intruder_timeout_s, "a track unheard (no report, usable "
                                   "or not) for this long has left and is forgotten, s", min_value=0.1, max_value=600.0),
        proximity_range_m=declare(node, "proximity_range_m", d.proximity_range_m, "a track this close horizontally "
                                  "that cannot be used makes the advisory degraded, m", min_value=1.0, max_value=1.0e6),
        proximity_vertical_m=declare(node, "proximity_vertical_m", d.proximity_vertical_m, "... unless known to be "
                                     "more than this above or below, m", min_value=1.0, max_value=1.0e5),
        speed_tolerance_mps=declare(node, "speed_tolerance_mps", d.speed_tolerance_mps, "speeds this far outside the model's "
                                    "range are clipped into it; beyond, invalid", min_value=0.0, max_value=50.0),
        max_position_m=declare(node, "max_position_m", d.max_position_m, "largest usable |x| or |y| in m",
                               min_value=1.0, max_value=1.0e9),
        max_future_s=declare(node, "max_future_s", d.max_future_s, "a stamp this far ahead of the clock is rejected, s",
                             min_value=0.0, max_value=60.0),
    )
    rate = declare(node, "diagnostics_rate_hz", 1.0, "health messages on /diagnostics per wall-clock second",
                   read_only=True, min_value=0.01, max_value=100.0)
    executor = declare(node, "executor", "events", "rclpy executor: events (C++, lowest latency) or "
                       "single_threaded", read_only=True, choices=EXECUTOR_KINDS)
    return AdvisoryParams(weights_path, policy_type, variant, bands, mode_by_name(initial), fusion, period_s, rate,
                          executor, limits)


def declare_coc_margin(node, kind: str) -> float:
    """coc_margin, whose default depends on the policy kind (declared once the policy is
    loaded; a managed node configured again keeps the value it has)."""
    if node.has_parameter("coc_margin"):
        return float(node.get_parameter("coc_margin").value)
    try:
        return declare(node, "coc_margin", DEFAULT_COC_MARGIN[kind], "online cost favouring COC: alert only "
                       f"when it beats COC by this much Q (default for a {kind} policy: {DEFAULT_COC_MARGIN[kind]})",
                       min_value=0.0, max_value=10.0)
    except ValueError as exc:
        raise StartupError(f"advisory_node: {exc}") from exc


def declare_reversal_margin(node, default: float = DEFAULT_REVERSAL_MARGIN) -> float:
    """reversal_margin, whose default is the policy's (declared once the policy is loaded: the
    margin its weights file records, core.advisor.policy_reversal_margin; a memoryless policy
    takes only 0: its contract has no mode, and the Advisor refuses any other)."""
    if node.has_parameter("reversal_margin"):
        return float(node.get_parameter("reversal_margin").value)
    try:
        return declare(node, "reversal_margin", float(default), "online cost against a reversal: a turn "
                       "against the encounter's last turn sense is charged this much Q on top of the policy's own "
                       "reversal cost, against the intruders the main policy answers (0: the policy's costs alone; "
                       f"default: the margin the policy's weights file records, here {float(default):g}; "
                       "a memoryless policy: 0 only)", min_value=0.0, max_value=10.0)
    except ValueError as exc:
        raise StartupError(f"advisory_node: {exc}") from exc


def watch_runtime_changes(node, apply) -> None:
    """Refuse changes of fixed parameters, check the changeable ones, then call
    apply(name, value) for each parameter of an accepted set."""
    reject_runtime_changes(node, allowed=RUNTIME_PARAMETERS)

    def check(params) -> SetParametersResult:
        for p in params:
            if p.name == "fusion_mode" and p.value not in FUSION_MODES:
                return SetParametersResult(successful=False, reason=f"fusion_mode must be one of {FUSION_MODES}")
        cycle = getattr(node, "cycle", None)
        for p in params:
            if (p.name == "reversal_margin" and cycle is not None and float(p.value) != 0.0
                    and cycle.advisor.space.kind != "coherent"):
                return SetParametersResult(successful=False, reason="reversal_margin: a memoryless policy has no "
                                           "advisory mode to reverse against; only 0")
        changes = {p.name: float(p.value) for p in params if p.name in RUNTIME_LIMITS}
        if cycle is not None and changes:
            problems = cycle.limits.problems(**changes)
            if problems:
                return SetParametersResult(successful=False, reason="; ".join(problems))
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(check)
    node.add_post_set_parameters_callback(lambda params: [apply(p.name, p.value) for p in params])
