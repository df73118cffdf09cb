"""advisory_node: the trained policy as a ROS node.

Every advisory period it forms the relative state of each intruder from the latest
ownship and intruder states (extrapolated to the cycle time), evaluates the policy, fuses
the pairwise Q-values, and publishes an Advisory. A cycle is computed as soon as the
states that complete it have arrived (every state stamped at or after the cycle time), or
at the cycle time plus max_wait_s with whatever there is. Any bad, stale or missing input
makes that cycle's advisory invalid, with the reason; the node never dies on a message.
"""
from __future__ import annotations

import math
import time

import numpy as np
import torch
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn
from rclpy.node import Node

from acas_msgs_py.msg import Advisory, AircraftState, AircraftStateArray

from ..common import (
    EXECUTOR_KINDS,
    SHUTDOWN_REASON,
    TOPIC_ADVISORY,
    TOPIC_INTRUDER_ARRAY,
    TOPIC_INTRUDER_STATES,
    TOPIC_OWNSHIP_STATE,
    StartupError,
    declare,
    now_s,
    reject_runtime_changes,
    run_node,
    s_to_stamp,
    stamp_to_s,
)
from ..core.actions import ACTION_NAMES, COC, NUM_ACTIONS
from ..core.advisor import DEFAULT_COC_MARGIN, FUSION_MODES, INITIAL_MODE, MODE_NAMES, MODE_SENSE, Advisor, mode_by_name
from ..core.checkpoint import WeightsFileError
from ..core.policy import POLICY_TYPES, POLICY_VARIANTS, default_policy_path, load_policy_file
from ..core.world import Kinematics, alert_bank, period_boundary_at_or_after, relative_states_at
from ..qos import ADVISORY_QOS, DIAGNOSTICS_QOS, STATE_QOS

INVALID_CODE = Advisory.INVALID
DEACTIVATED_REASON = "advisory node deactivated"
RUNTIME_PARAMETERS = ("fusion_mode", "coc_margin", "max_state_age_s", "max_wait_s", "intruder_timeout_s")


MAX_REASON_CHARS = 1000
"""Bound of an invalid advisory's reason: every problem is listed up to here, then a count."""


def bounded_reason(problems: list[str], limit: int = MAX_REASON_CHARS) -> str:
    """Problems joined with '; ', cut at whole problems to stay under limit characters."""
    problems = list(dict.fromkeys(problems))
    out: list[str] = []
    used = 0
    for i, p in enumerate(problems):
        more = f"; and {len(problems) - i} more problem(s)"
        if used + len(p) + 2 > limit - len(more):
            return "; ".join(out) + more if out else (p[:limit - len(more) - 3] + "..." + more)
        out.append(p)
        used += len(p) + 2
    return "; ".join(out)


def check_state(msg: AircraftState, frame_id: str, speed_range: tuple[float, float], max_position_m: float) -> list[str]:
    """Every reason a state message cannot be used (empty: usable)."""
    problems = []
    if msg.header.frame_id != frame_id:
        problems.append(f"unknown frame {msg.header.frame_id[:64]!r} (expected {frame_id!r})")
    values = {"position.x": msg.position.x, "position.y": msg.position.y,
              "heading_rad": msg.heading_rad, "ground_speed_mps": msg.ground_speed_mps}
    for name, value in values.items():
        if not math.isfinite(value):
            problems.append(f"non-finite {name} ({value})")
    for name in ("position.x", "position.y"):
        if math.isfinite(values[name]) and abs(values[name]) > max_position_m:
            problems.append(f"{name} {values[name]:.6g} m beyond +-{max_position_m:.0f} m")
    lo, hi = speed_range
    speed = msg.ground_speed_mps
    if math.isfinite(speed) and not lo <= speed <= hi:
        problems.append(f"ground speed {speed:.6g} m/s outside {lo:.1f}..{hi:.1f} m/s")
    return problems


class AdvisoryLogic:
    """The advisory node's work, shared by the plain node and the managed (lifecycle) one:
    parameters, policy loading (`_configure`), inputs, cycles, health, teardown."""

    active = True

    def _track(self, entity):
        self._entities.append(entity)
        return entity

    def _configure(self) -> None:
        """Load and check the policy, create the streams and timers (StartupError: why not)."""
        self._entities = []
        # a cycle is a batch of a few states: one thread, no thread-pool wake-ups in the tail
        torch.set_num_threads(1)
        path = self.weights_path or str(default_policy_path(self.policy_type, self.policy_variant))
        try:
            self.policy = load_policy_file(path, self.policy_type)
        except (WeightsFileError, OSError, ValueError, KeyError) as exc:
            raise StartupError(f"advisory_node: cannot use {self.policy_type} weights_path {path!r}: {exc}") from exc
        kind = self.policy.output_space.kind
        try:
            if self.has_parameter("coc_margin"):  # a managed node configured again
                self.coc_margin = float(self.get_parameter("coc_margin").value)
            else:
                self.coc_margin = declare(self, "coc_margin", DEFAULT_COC_MARGIN[kind],
                                          "online cost favouring COC: alert only when it beats COC by this much "
                                          f"Q (default for a {kind} policy: {DEFAULT_COC_MARGIN[kind]})",
                                          min_value=0.0, max_value=10.0)
            self.advisor = Advisor(self.policy, self.coc_margin, self.fusion)
        except ValueError as exc:
            raise StartupError(f"advisory_node: {exc}") from exc
        self.mode = self.initial_mode if kind == "coherent" else INITIAL_MODE
        mc = self.policy.model_config
        if self.period_s <= 0.0:
            self.period_s = mc.dt_s
        elif abs(self.period_s - mc.dt_s) > 1e-9:
            self.get_logger().warn(f"advisory_period_s {self.period_s} s differs from the policy's dt "
                                   f"{mc.dt_s} s: the policy was trained for {mc.dt_s} s periods")
        self.range_max_m = mc.range_max_m
        self.model_speed = (mc.speed_min_mps, mc.speed_max_mps)
        self.accept_speed = (max(0.0, mc.speed_min_mps - self.speed_tol), mc.speed_max_mps + self.speed_tol)
        self.policy_name = f"{self.policy_type}:{path.rsplit('/', 1)[-1]}"
        self.ownship: Kinematics | None = None
        self.intruders: dict[str, Kinematics] = {}
        self.last_stamp: dict[str, float] = {}
        self.rejected: list[str] = []
        self.intruder_ever = False
        self.next_cycle_s: float | None = None
        self.last_code: int | None = None
        self.cycles = 0
        self.pub = self._track(self.create_publisher(Advisory, TOPIC_ADVISORY, ADVISORY_QOS))
        self._track(self.create_subscription(AircraftState, TOPIC_OWNSHIP_STATE, self._on_ownship, STATE_QOS))
        self._track(self.create_subscription(AircraftState, TOPIC_INTRUDER_STATES, self._on_intruder, STATE_QOS))
        self._track(self.create_subscription(AircraftStateArray, TOPIC_INTRUDER_ARRAY, self._on_intruder_array,
                                             STATE_QOS))
        # cycles normally run on the message that completes them; the timer catches max_wait_s
        self._track(self.create_timer(min(self.period_s / 10.0, 0.05), self._on_timer))
        # health on /diagnostics, on the wall clock so it keeps coming while a sim clock stops
        self.invalid_cycles = 0
        self.last_invalid_reason = ""
        self.last_cycle_valid: bool | None = None
        self.last_cycle_wall_s: list[float] = []
        self.diag_pub = self._track(self.create_publisher(DiagnosticArray, "/diagnostics", DIAGNOSTICS_QOS))
        self._track(self.create_timer(1.0 / self.diagnostics_rate_hz, self._publish_diagnostics,
                                      clock=Clock(clock_type=ClockType.STEADY_TIME)))
        self.get_logger().info(f"advisory node ready: {self.policy_name} ({kind}), period {self.period_s} s, "
                               f"fusion {self.fusion}, COC margin {self.coc_margin}, frame {self.frame_id!r}, "
                               f"starting in mode {MODE_NAMES[self.mode]}")


    def _destroy_entities(self) -> None:
        for entity in getattr(self, "_entities", []):
            for destroy in (self.destroy_subscription, self.destroy_timer, self.destroy_publisher):
                try:
                    if destroy(entity):
                        break
                except Exception:  # not of that kind
                    continue
        self._entities = []

    def _declare_or_stop(self) -> None:
        try:
            self._declare_parameters()
        except ValueError as exc:
            raise StartupError(f"advisory_node: {exc}") from exc

    def _declare_parameters(self) -> None:
        self.weights_path = declare(self, "weights_path", "",
                                    "policy file (.pt weights for dqn, .npz score table for table); "
                                    "empty: the shipped file of policy_type", read_only=True)
        self.policy_type = declare(self, "policy_type", "dqn",
                                   "policy behind the advisories: dqn (the network) or table (the score table)",
                                   read_only=True, choices=POLICY_TYPES)
        self.policy_variant = declare(self, "policy_variant", "coherent",
                                      "shipped policy used when weights_path is empty: coherent (advisory mode in "
                                      "the state) or paper (the paper's memoryless MDP)",
                                      read_only=True, choices=tuple(POLICY_VARIANTS))
        initial = declare(self, "initial_mode", MODE_NAMES[INITIAL_MODE],
                          "mode a (re)started node assumes in force until its first advisory: "
                          + ", ".join(MODE_NAMES), read_only=True, choices=MODE_NAMES)
        self.initial_mode = mode_by_name(initial)
        self.fusion = declare(self, "fusion_mode", "max_sum", "multi-intruder fusion of pairwise Q-values",
                              choices=FUSION_MODES)
        self.period_s = declare(self, "advisory_period_s", 0.0, "advisory period in s; 0: the policy's dt",
                                read_only=True, min_value=0.0, max_value=60.0)
        self.frame_id = declare(self, "frame_id", "map", "the local ENU frame states must be in", read_only=True)
        self.max_age_s = declare(self, "max_state_age_s", 1.0, "oldest usable state at a cycle, s",
                                 min_value=0.0, max_value=60.0)
        self.max_wait_s = declare(self, "max_wait_s", 0.5, "how long a cycle waits for its completing states, s",
                                  min_value=0.0, max_value=10.0)
        self.intruder_timeout_s = declare(self, "intruder_timeout_s", 15.0,
                                          "an intruder unheard for this long has left and is dropped, s",
                                          min_value=0.1, max_value=600.0)
        self.speed_tol = declare(self, "speed_tolerance_mps", 2.0,
                                 "speeds this far outside the model's range are clipped into it; beyond, invalid",
                                 min_value=0.0, max_value=50.0)
        self.max_position_m = declare(self, "max_position_m", 1.0e6, "largest usable |x| or |y| in m",
                                      min_value=1.0, max_value=1.0e9)
        self.max_future_s = declare(self, "max_future_s", 0.5, "a stamp this far ahead of the clock is rejected, s",
                                    min_value=0.0, max_value=60.0)
        self.diagnostics_rate_hz = declare(self, "diagnostics_rate_hz", 1.0, "health messages on /diagnostics per "
                                           "wall-clock second", read_only=True, min_value=0.01, max_value=100.0)
        self.executor_kind = declare(self, "executor", "events",
                                     "rclpy executor: events (C++, lowest latency) or single_threaded",
                                     read_only=True, choices=EXECUTOR_KINDS)
        reject_runtime_changes(self, allowed=RUNTIME_PARAMETERS)
        self.add_on_set_parameters_callback(self._check_params)
        # Applied only once every set callback accepted the whole set (a refused set changes nothing).
        self.add_post_set_parameters_callback(self._apply_params)

    def _check_params(self, params):
        from rcl_interfaces.msg import SetParametersResult
        for p in params:
            if p.name == "fusion_mode" and p.value not in FUSION_MODES:
                return SetParametersResult(successful=False, reason=f"fusion_mode must be one of {FUSION_MODES}")
        return SetParametersResult(successful=True)

    def _apply_params(self, params) -> None:
        for p in params:
            if p.name == "fusion_mode":
                self.fusion = p.value
                self.advisor.fusion = p.value
            elif p.name == "coc_margin":
                self.coc_margin = float(p.value)
                self.advisor = Advisor(self.policy, self.coc_margin, self.fusion)
            elif p.name == "max_state_age_s":
                self.max_age_s = float(p.value)
            elif p.name == "max_wait_s":
                self.max_wait_s = float(p.value)
            elif p.name == "intruder_timeout_s":
                self.intruder_timeout_s = float(p.value)

    # ------------------------------------------------------------------ input
    def _accept(self, msg: AircraftState, role: str) -> tuple[str, Kinematics] | None:
        try:
            who = role if role == "ownship" else (msg.aircraft_id or "")
            if role != "ownship" and not who:
                self.rejected.append("intruder state with an empty aircraft_id")
                return None
            problems = check_state(msg, self.frame_id, self.accept_speed, self.max_position_m)
            t = stamp_to_s(msg.header.stamp)
            last = self.last_stamp.get(who)
            now = now_s(self)
            if last is not None and t < last:
                problems.append(f"out-of-order stamp {t:.3f} s (latest {last:.3f} s)")
            elif now > 0.0 and t > now + self.max_future_s:  # now 0: the clock not yet received
                problems.append(f"stamp {t:.3f} s ahead of the clock ({now:.3f} s)")
            if problems:
                self.rejected.extend(f"{who[:64]}: {p}" for p in problems)
                return None
            self.last_stamp[who] = t
            speed = float(np.clip(msg.ground_speed_mps, *self.model_speed))
            return who, Kinematics(t, msg.position.x, msg.position.y, msg.heading_rad, speed)
        except Exception as exc:  # a malformed message must never take the node down
            self.rejected.append(f"{role}: unreadable state ({exc})")
            return None

    def _on_ownship(self, msg: AircraftState) -> None:
        got = self._accept(msg, "ownship")
        if got is not None:
            self.ownship = got[1]
        self._try_cycle()

    def _on_intruder(self, msg: AircraftState) -> None:
        self._take_intruder(msg)
        self._try_cycle()

    def _take_intruder(self, msg: AircraftState) -> None:
        got = self._accept(msg, "intruder")
        if got is not None:
            self.intruders[got[0]] = got[1]
            self.intruder_ever = True

    def _on_intruder_array(self, msg: AircraftStateArray) -> None:
        """All traffic in one message (a tracker, an ADS-B receiver): every state is taken as
        if it came alone, then the cycle is tried once."""
        try:
            for state in msg.states:
                if state.header.stamp.sec == 0 and state.header.stamp.nanosec == 0:
                    state.header.stamp = msg.header.stamp
                    state.header.frame_id = state.header.frame_id or msg.header.frame_id
                self._take_intruder(state)
        except Exception as exc:  # a malformed message must never take the node down
            self.rejected.append(f"intruder array: unreadable ({exc})")
        self._try_cycle()

    # ------------------------------------------------------------------ cycle
    def _on_timer(self) -> None:
        self._try_cycle()

    def _try_cycle(self) -> None:
        if not self.active:
            return
        try:
            now = now_s(self)
            if now <= 0.0:
                return  # sim time not started
            if self.next_cycle_s is None:
                self.next_cycle_s = period_boundary_at_or_after(now, self.period_s)
            t_c = self.next_cycle_s
            if now < t_c:
                return
            complete = self.ownship is not None and self.ownship.t_s >= t_c - 1e-9 and bool(self.intruders) and all(
                k.t_s >= t_c - 1e-9 for k in self.intruders.values() if t_c - k.t_s < self.intruder_timeout_s)
            if not complete and now < t_c + self.max_wait_s:
                return
            self._run_cycle(t_c)
            self.next_cycle_s = t_c + self.period_s
            if now >= self.next_cycle_s + self.period_s:  # fell behind (paused clock, jump): skip ahead
                self.next_cycle_s = period_boundary_at_or_after(now, self.period_s)
        except Exception as exc:
            self.get_logger().error(f"advisory cycle failed: {exc!r}")
            self._publish_invalid(self.next_cycle_s or now_s(self), f"internal error: {exc!r}", [])
            if self.next_cycle_s is not None:
                self.next_cycle_s += self.period_s

    def _run_cycle(self, t_c: float) -> None:
        reasons = list(dict.fromkeys(self.rejected))
        self.rejected.clear()
        for who in [k for k, v in self.intruders.items() if t_c - v.t_s >= self.intruder_timeout_s]:
            del self.intruders[who]
        ids = sorted(self.intruders)
        if self.ownship is None:
            reasons.append("no ownship state received")
        elif t_c - self.ownship.t_s > self.max_age_s:
            reasons.append(f"ownship state {t_c - self.ownship.t_s:.2f} s old (max {self.max_age_s} s)")
        if not ids and not self.intruder_ever:
            reasons.append(f"no intruder state received on {TOPIC_INTRUDER_STATES} or {TOPIC_INTRUDER_ARRAY}")
        for who in ids:
            age = t_c - self.intruders[who].t_s
            if age > self.max_age_s:
                reasons.append(f"{who}: state {age:.2f} s old (max {self.max_age_s} s)")
        if reasons:
            self._publish_invalid(t_c, bounded_reason(reasons), ids)
            return
        msg = Advisory()
        s_to_stamp(t_c, msg.header.stamp)
        msg.header.frame_id = self.frame_id
        msg.intruder_ids = ids
        msg.policy = self.policy_name
        msg.fusion = self.fusion
        msg.valid = True
        if ids:
            states = relative_states_at(self.ownship, [self.intruders[i] for i in ids], t_c)
            code, self.mode, fused = self.advisor.decide_fused(states, self.mode)
        else:
            code, self.mode, fused = COC, INITIAL_MODE, None
        self._fill_mode(msg)
        msg.code = int(code)
        msg.commanded_bank_deg = alert_bank(code)
        msg.q_values = (np.full(NUM_ACTIONS, np.nan) if fused is None else fused).astype(np.float32)
        self.pub.publish(msg)
        self.cycles += 1
        self._count_cycle(True)
        if code != self.last_code:
            self.get_logger().info(f"t={t_c:.1f} s advisory {ACTION_NAMES[code]} against {', '.join(ids) or 'none'}")
        self.last_code = code

    def _count_cycle(self, valid: bool) -> None:
        self.last_cycle_valid = valid
        self.last_cycle_wall_s.append(time.monotonic())
        del self.last_cycle_wall_s[:-20]

    def diagnostic_status(self) -> DiagnosticStatus:
        """OK while cycles are valid; WARN when the last cycle was invalid (inputs missing,
        stale or bad) or no cycle has run yet; ERROR after an internal error."""
        status = DiagnosticStatus(name=f"{self.get_fully_qualified_name()}: advisories", hardware_id=self.policy_name)
        now = now_s(self)
        if self.last_cycle_valid is None:
            status.level, status.message = DiagnosticStatus.WARN, "no advisory cycle yet"
        elif self.last_cycle_valid:
            status.level, status.message = DiagnosticStatus.OK, f"advisory {ACTION_NAMES[self.last_code]}" \
                if self.last_code is not None and self.last_code < NUM_ACTIONS else "valid"
        elif self.last_invalid_reason.startswith("internal error"):
            status.level, status.message = DiagnosticStatus.ERROR, self.last_invalid_reason[:200]
        else:
            status.level, status.message = DiagnosticStatus.WARN, f"invalid: {self.last_invalid_reason[:200]}"
        stamps = self.last_cycle_wall_s
        rate = (len(stamps) - 1) / (stamps[-1] - stamps[0]) if len(stamps) > 1 and stamps[-1] > stamps[0] else 0.0
        ages = {"ownship": now - self.ownship.t_s} if self.ownship is not None else {}
        ages.update({who: now - k.t_s for who, k in self.intruders.items()})
        values = {"policy": self.policy_name, "policy_kind": self.policy.output_space.kind,
                  "mode": MODE_NAMES[self.mode], "cycle_rate_hz_wall": f"{rate:.3f}",
                  "advisory_period_s": f"{self.period_s:g}", "valid_cycles": str(self.cycles),
                  "invalid_cycles": str(self.invalid_cycles), "last_invalid_reason": self.last_invalid_reason[:500],
                  "intruders": str(len(self.intruders)), "coc_margin": f"{self.coc_margin:g}", "fusion": self.fusion}
        values.update({f"input_age_s.{who}": f"{age:.3f}" for who, age in sorted(ages.items())})
        status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        return status

    def _publish_diagnostics(self) -> None:
        try:
            arr = DiagnosticArray()
            arr.header.stamp = self.get_clock().now().to_msg()
            arr.status = [self.diagnostic_status()]
            self.diag_pub.publish(arr)
        except Exception as exc:  # health reporting must never take the node down
            self.get_logger().warn(f"diagnostics failed: {exc!r}")

    def _fill_mode(self, msg: Advisory) -> None:
        msg.mode = int(self.mode)
        msg.mode_name = MODE_NAMES[self.mode]
        msg.last_sense = int(MODE_SENSE[self.mode])

    def _publish_invalid(self, t_s: float, reason: str, ids: list[str]) -> None:
        """An advisory that must not be followed; the mode in force stays as it was."""
        msg = Advisory()
        if hasattr(self, "mode"):
            self._fill_mode(msg)
        s_to_stamp(max(t_s, 0.0), msg.header.stamp)
        msg.header.frame_id = self.frame_id
        msg.code = INVALID_CODE
        msg.commanded_bank_deg = float("nan")
        msg.q_values = np.full(NUM_ACTIONS, np.nan, dtype=np.float32)
        msg.intruder_ids = list(ids)
        msg.valid = False
        msg.reason = reason[:MAX_REASON_CHARS]
        msg.policy = getattr(self, "policy_name", "")
        msg.fusion = getattr(self, "fusion", "")
        self.pub.publish(msg)
        if hasattr(self, "invalid_cycles"):
            self.invalid_cycles += 1
            self.last_invalid_reason = msg.reason
            self._count_cycle(False)
        if self.last_code != INVALID_CODE:
            self.get_logger().warn(f"t={t_s:.1f} s advisory INVALID: {reason}")
        self.last_code = INVALID_CODE

    def publish_shutdown(self) -> None:
        if not getattr(self, "_entities", None):
            return  # a managed node never configured, or cleaned up: nothing was advised
        self._publish_invalid(now_s(self), SHUTDOWN_REASON, sorted(self.intruders))
        time.sleep(0.3)  # let the reliable, transient-local last message leave


class AdvisoryNode(AdvisoryLogic, Node):
    """The advisory node: configured at start (a bad policy file stops it with the reason)."""

    def __init__(self, **node_kwargs):
        super().__init__("advisory_node", **node_kwargs)
        self._declare_or_stop()
        self._configure()


class ManagedAdvisoryNode(AdvisoryLogic, LifecycleNode):
    """The advisory node as a lifecycle (managed) node: configure loads and checks the policy,
    activate starts the advisories, deactivate publishes an invalid advisory saying so."""

    active = False

    def __init__(self, **node_kwargs):
        super().__init__("advisory_node", **node_kwargs)
        self._declare_or_stop()

    def on_configure(self, state) -> TransitionCallbackReturn:
        try:
            self._configure()
        except StartupError as exc:
            self.get_logger().error(f"configure failed: {exc}")
            self._destroy_entities()
            return TransitionCallbackReturn.FAILURE
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state) -> TransitionCallbackReturn:
        self.active = True
        self.next_cycle_s = None  # cycles resume from the next period boundary
        self.get_logger().info("activated: issuing advisories")
        return TransitionCallbackReturn.SUCCESS

    def on_deactivate(self, state) -> TransitionCallbackReturn:
        self.active = False
        self._publish_invalid(now_s(self), DEACTIVATED_REASON, sorted(self.intruders))
        self.get_logger().info("deactivated: advisories stopped")
        return TransitionCallbackReturn.SUCCESS

    def on_cleanup(self, state) -> TransitionCallbackReturn:
        self._destroy_entities()
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state) -> TransitionCallbackReturn:
        return TransitionCallbackReturn.SUCCESS


def main(args=None) -> int:
    return run_node(AdvisoryNode, args, on_shutdown=lambda node: node.publish_shutdown())


def main_managed(args=None) -> int:
    """`advisory_node_managed`: the lifecycle variant (ros2 lifecycle set ... configure / activate)."""
    return run_node(ManagedAdvisoryNode, args, on_shutdown=lambda node: node.publish_shutdown())


if __name__ == "__main__":
    raise SystemExit(main())
