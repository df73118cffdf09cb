"""advisory_node: the trained policy as a ROS node, an adapter of `core.cycle.AdvisoryCycle`.

Messages in (ownship and intruder states), the cycle asked on every message and timer tick,
an Advisory out whenever a cycle is due (valid, or invalid with every reason; see the core
module for when a cycle runs). The node never dies on a message; a missing or bad policy
file stops it at start with what is wrong.
"""
from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.node import Node

from acas_msgs_py.msg import Advisory, AircraftState, AircraftStateArray

from .. import topics
from ..common import StartupError, now_s, run_node
from ..core.actions import ACTION_NAMES, advisory_label
from ..core.advisor import MODE_NAMES, Advisor, policy_reversal_margin
from ..core.cycle import AdvisoryCycle, CycleResult
from ..core.policy import default_policy_path, envelope_band_paths, load_policy_file, with_bands
from ..core.timing import PeriodClock
from ..core.weights_file import WeightsFileError
from ..qos import ADVISORY_QOS, DIAGNOSTICS_QOS, STATE_QOS
from ..wire import advisory_bytes, read_state, read_state_array
from .advisory_diagnostics import CycleRate, diagnostic_array, diagnostic_status
from .advisory_params import (
    RUNTIME_LIMITS,
    declare_advisory_params,
    declare_coc_margin,
    declare_reversal_margin,
    watch_runtime_changes,
)

LAST_MESSAGE_ACK_TIMEOUT_S = 2.0
"""How long shutdown waits for the subscribers to acknowledge the last advisory."""
MAX_HELD_STATES = 1000
"""Most intruder messages held unread while the cycle waits for the ownship's state (more
are read at once)."""



def band_paths(setting: str, weights_path: str, variant: str) -> list[str]:
    """The envelope_bands parameter as files: auto is the variant's shipped band tables for the
    shipped policy (weights_path empty) and none for a policy file given; none is none."""
    setting = setting.strip()
    if setting == "none" or (setting == "auto" and weights_path):
        return []
    if setting == "auto":
        return [str(b) for b in envelope_band_paths(variant)]
    return [b.strip() for b in setting.split(",") if b.strip()]

class AdvisoryAdapter:
    """What the plain node and the managed one share: configure, inputs, cycles, teardown."""

    active = True
    cycle: AdvisoryCycle | None = None
    hold_intruder_states = True
    """Hold a burst of intruder messages unread while no cycle can run before the ownship's
    state (`AdvisoryCycle.awaits_ownship`), then read them in one pass: the same cycles, at
    a fraction of the per-message cost (tests/ros/test_advisory_hold.py holds them equal)."""

    def _setup(self) -> None:
        self.params = declare_advisory_params(self)
        self.executor_kind = self.params.executor_kind
        self.rate = CycleRate()
        self.last_code: int | None = None
        self.last_degraded = False
        self.pub = self.diag_pub = None
        self._subscriptions_and_timers: list = []
        self._held: list[tuple[float, bytes]] = []
        watch_runtime_changes(self, self._apply_param)

    def _configure(self, create_publisher) -> None:
        """Load and check the policy, build the cycle, create the streams (StartupError: why not)."""
        import torch
        torch.set_num_threads(1)  # a cycle is a batch of a few states: no thread-pool wake-ups
        p = self.params
        path = p.weights_path or str(default_policy_path(p.policy_type, p.policy_variant))
        try:
            policy = load_policy_file(path, p.policy_type)
        except (WeightsFileError, OSError, ValueError, KeyError) as exc:
            raise StartupError(f"advisory_node: cannot use {p.policy_type} weights_path {path!r}: {exc}") from exc
        bands = band_paths(p.envelope_bands, p.weights_path, p.policy_variant)
        try:
            policy = with_bands(policy, bands)
            kind = policy.output_space.kind
            advisor = Advisor(policy, declare_coc_margin(self, kind), p.fusion,
                              reversal_margin=declare_reversal_margin(self, policy_reversal_margin(policy)))
        except (WeightsFileError, OSError, ValueError, KeyError) as exc:
            raise StartupError(f"advisory_node: cannot use envelope_bands {', '.join(bands)}: {exc}") from exc
        dt_s = policy.model_config.dt_s
        clock = PeriodClock.for_policy(p.advisory_period_s, dt_s)
        if abs(clock.period_s - dt_s) > 1e-9:
            self.get_logger().warn(f"advisory_period_s {clock.period_s} s differs from the policy's dt {dt_s} s: "
                                   f"the policy was trained for {dt_s} s periods")
        self.cycle = AdvisoryCycle(advisor, clock, p.limits, p.initial_mode)
        self.policy_name = f"{p.policy_type}:{path.rsplit('/', 1)[-1]}" + "".join(
            f"+{b.rsplit('/', 1)[-1]}" for b in bands)
        self.pub = create_publisher(Advisory, topics.ADVISORY, ADVISORY_QOS)
        self.diag_pub = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, DIAGNOSTICS_QOS)
        self._subscriptions_and_timers = [
            self.create_subscription(AircraftState, topics.OWNSHIP_STATE, self._on_ownship, STATE_QOS, raw=True),
            self.create_subscription(AircraftState, topics.INTRUDER_STATES, self._on_intruder, STATE_QOS, raw=True),
            self.create_subscription(AircraftStateArray, topics.INTRUDER_ARRAY, self._on_array, STATE_QOS, raw=True),
            # cycles normally run on the message that completes them; the timer catches max_wait_s
            self.create_timer(min(clock.period_s / 10.0, 0.05), self._try_cycle),
            # health on the wall clock, so it keeps coming while a sim clock stops
            self.create_timer(1.0 / p.diagnostics_rate_hz, self._publish_diagnostics,
                              clock=Clock(clock_type=ClockType.STEADY_TIME)),
        ]
        self.get_logger().info(
            f"advisory node ready: {self.policy_name} ({policy.output_space.kind}), period {clock.period_s} s, "
            f"fusion {advisor.fusion}, COC margin {advisor.coc_margin}, reversal margin {advisor.reversal_margin}, "
            f"frame {p.limits.frame_id!r}, "
            f"starting in mode {MODE_NAMES[self.cycle.mode]}")

    def _apply_param(self, name: str, value) -> None:
        cycle = self.cycle
        if cycle is None:
            return
        self._take_held()  # held states were sent under the limits before the change
        if name == "fusion_mode":
            cycle.advisor.fusion = value
        elif name in ("coc_margin", "reversal_margin"):
            old = cycle.advisor
            margins = {"coc_margin": old.coc_margin, "reversal_margin": old.reversal_margin, name: float(value)}
            cycle.advisor = Advisor(old.policy, margins["coc_margin"], old.fusion,
                                    reversal_margin=margins["reversal_margin"])
        elif name in RUNTIME_LIMITS:
            setattr(cycle.limits, name, float(value))

    # ------------------------------------------------------------------ input
    # The state streams are taken raw and read by `wire` straight into the core's reports
    # (rclpy's message objects cost most of the node's time over DDS). One clock reading per
    # message: it stamps the acceptance checks and asks the cycle. `now` is given only by
    # tests (the same inputs at the same times through two nodes).
    def _on_ownship(self, data: bytes, now: float | None = None) -> None:
        now = now_s(self) if now is None else now
        self._take_held()
        try:
            self.cycle.offer_ownship(read_state(data), now)
        except Exception as exc:  # a malformed message must never take the node down
            self.cycle.refuse(f"ownship: unreadable state ({exc})", ownship=True)
        self._try_cycle(now)

    def _on_intruder(self, data: bytes, now: float | None = None) -> None:
        now = now_s(self) if now is None else now
        cycle = self.cycle
        if (self.hold_intruder_states and cycle is not None and len(self._held) < MAX_HELD_STATES
                and cycle.awaits_ownship(now)):
            self._held.append((now, data))
            return
        self._take_held()
        self._offer_intruder(data, now)
        self._try_cycle(now)

    def _offer_intruder(self, data: bytes, now: float) -> None:
        try:
            self.cycle.offer_intruder(read_state(data), now)
        except Exception as exc:
            self.cycle.refuse(f"intruder: unreadable state ({exc})", ownship=False)

    def _take_held(self) -> None:
        """Offer the held intruder messages, in order, each at its arrival time."""
        if self._held:
            held, self._held = self._held, []
            if self.cycle is not None:
                for now, data in held:
                    self._offer_intruder(data, now)

    def _on_array(self, data: bytes, now: float | None = None) -> None:
        """All traffic in one message: each state taken as if it came alone (an unstamped
        one takes the array's stamp and frame), then the cycle tried once."""
        now = now_s(self) if now is None else now
        self._take_held()
        try:
            reports = read_state_array(data)
        except Exception as exc:
            self.cycle.refuse(f"intruder array: unreadable ({exc})", ownship=False)
            reports = []
        for report in reports:
            try:
                self.cycle.offer_intruder(report, now)
            except Exception as exc:
                self.cycle.refuse(f"intruder: unreadable state ({exc})", ownship=False)
        self._try_cycle(now)

    # ------------------------------------------------------------------ output
    def _try_cycle(self, now: float | None = None) -> None:
        self._take_held()
        if self.active and self.cycle is not None:
            result = self.cycle.step(now_s(self) if now is None else now)
            if result is not None:
                self._publish(result)

    def _publish(self, result: CycleResult) -> None:
        # written as CDR bytes (wire): the same Advisory on the topic, without building its object
        self.pub.publish(advisory_bytes(result, self.params.limits.frame_id, self.policy_name,
                                        self.cycle.advisor.fusion))
        self.rate.tick()
        if result.code != self.last_code or result.degraded != self.last_degraded:
            against = ", ".join(result.intruder_ids) or "none"
            if result.valid:
                lost = [f"{t.aircraft_id} ({t.reason})" for t in result.tracks if not t.in_decision and t.threat_possible]
                self.get_logger().info(f"t={result.t_s:.1f} s advisory {ACTION_NAMES[result.code]} against {against}"
                                       + (f"; degraded, not used: {'; '.join(lost)[:300]}" if lost else ""))
            else:
                self.get_logger().warn(f"t={result.t_s:.1f} s advisory {advisory_label(result.code, False)}: "
                                       f"{result.reason}")
        self.last_code, self.last_degraded = result.code, result.degraded

    def _publish_diagnostics(self) -> None:
        try:
            self._take_held()
            status = diagnostic_status(f"{self.get_fully_qualified_name()}: advisories", self.policy_name,
                                       self.cycle, self.rate, now_s(self))
            self.diag_pub.publish(diagnostic_array(self.get_clock().now().to_msg(), status))
        except Exception as exc:  # health reporting must never take the node down
            self.get_logger().warn(f"diagnostics failed: {exc!r}")

    def publish_final(self, reason: str) -> None:
        """An invalid advisory saying why advisories stop, acknowledged by the subscribers
        (reliable, transient local) before this returns, or after a bounded wait."""
        if self.cycle is None:
            return  # a managed node never configured, or cleaned up: nothing was advised
        self._take_held()
        self._publish(self.cycle.invalid(now_s(self), reason))
        self.pub.wait_for_all_acked(Duration(seconds=LAST_MESSAGE_ACK_TIMEOUT_S))


class AdvisoryNode(AdvisoryAdapter, Node):
    """The advisory node: configured at start (a bad policy file stops it with the reason)."""

    def __init__(self, **node_kwargs):
        super().__init__("advisory_node", **node_kwargs)
        self._setup()
        self._configure(self.create_publisher)


def main(args=None) -> int:
    return run_node(AdvisoryNode, args, on_shutdown=lambda node: node.publish_final(topics.SHUTDOWN_REASON))


if __name__ == "__main__":
    raise SystemExit(main())
