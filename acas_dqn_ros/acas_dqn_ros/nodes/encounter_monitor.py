"""encounter_monitor: separation, closest approach, loss-of-separation and NMAC flags,
RViz markers, and a JSON summary when the encounter ends."""
from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np
from geometry_msgs.msg import Point
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from acas_msgs_py.msg import (
    Advisory,
    AircraftState,
    AircraftStateArray,
    EncounterStatus,
    IntruderSeparation,
    TrackStatus,
)

from .. import topics
from ..common import (
    StartupError,
    declare,
    now_s,
    reject_runtime_changes,
    run_node,
    s_to_stamp,
    stamp_to_s,
)
from ..core.actions import COC, NUM_ACTIONS, advisory_label, advisory_rgb
from ..core.config import EncounterModelConfig
from ..core.statistics import alert_statistics
from ..core.scenario import load_scenario
from ..core.timing import DEFAULT_ENCOUNTER_START_S, PeriodClock
from ..core.world import EncounterSeparation, Kinematics, SeparationFigures, SeparationLimits, closest_approach
from ..qos import ADVISORY_SUB_QOS, MARKER_QOS, STATE_QOS, STATUS_QOS


FALLBACK_QUIET_S = 2.0
"""Wall time without any aircraft state after which an encounter past its end is ended
anyway (a stream that stopped before its end)."""
UNHEARD_INTRUDERS_WAIT_S = 5.0
"""Wall time an ownship past the end waits for the first state of an intruder stream not heard
at all (its discovery can lag on a loaded machine), before the encounter ends without one."""


class EncounterMonitor(Node):
    def __init__(self):
        super().__init__("encounter_monitor")
        defaults = EncounterModelConfig()
        try:
            self.frame_id = declare(self, "frame_id", "map", "frame of the states and markers", read_only=True)
            self.r_min_m = declare(self, "los_threshold_m", defaults.r_min_m, "loss of separation below this, m",
                                   read_only=True, min_value=0.0, max_value=1e5)
            self.nmac_m = declare(self, "nmac_threshold_m", defaults.nmac_m, "NMAC below this, m",
                                  read_only=True, min_value=0.0, max_value=1e5)
            self.nmac_vertical_m = declare(self, "nmac_vertical_threshold_m", defaults.nmac_vertical_m,
                                           "NMAC: and vertically within this, m (100 ft)",
                                           read_only=True, min_value=0.0, max_value=1e5)
            self.los_vertical_m = declare(self, "los_vertical_threshold_m", defaults.los_vertical_m,
                                          "loss of separation: and vertically within this, m (250 ft, ASTM F3442)",
                                          read_only=True, min_value=0.0, max_value=1e5)
            self.start_s = declare(self, "encounter_start_s", DEFAULT_ENCOUNTER_START_S, "ROS time at which the encounter starts, s",
                                   read_only=True, min_value=0.0, max_value=1e10)
            self.duration_s = declare(self, "duration_s", 0.0, "encounter length, s; 0: the scenario's, in whole "
                                      "advisory periods (no scenario: until shutdown)",
                                      read_only=True, min_value=0.0, max_value=1e6)
            self.summary_path = declare(self, "summary_path", "", "write the encounter summary JSON here",
                                        read_only=True)
            scenario = declare(self, "scenario", "", "scenario name or YAML path (its name goes in the summary, "
                               "its duration is the default duration_s)", read_only=True)
            self.exit_when_done = declare(self, "exit_when_done", False,
                                          "exit (status 0) once the encounter has ended and its summary is out",
                                          read_only=True)
            self.period_s = declare(self, "advisory_period_s", defaults.dt_s,
                                    "period at whose boundaries aircraft turn (the model's dt), s",
                                    read_only=True, min_value=0.01, max_value=600.0)
            self.marker_period_s = declare(self, "marker_period_s", 0.5, "simulated seconds between marker updates",
                                           read_only=True, min_value=0.01, max_value=60.0)
            self.periods = PeriodClock(self.period_s)
            self.scenario = ""
            if scenario:
                spec = load_scenario(scenario)
                self.scenario = spec.name
                if self.duration_s == 0.0:
                    self.duration_s = self.periods.whole_periods(spec.duration_s)
            self.periods.check_start(self.start_s)
        except (ValueError, FileNotFoundError) as exc:
            raise StartupError(f"encounter_monitor: {exc}") from exc
        reject_runtime_changes(self)
        self.own: Kinematics | None = None
        self.own_id = "ownship"
        self.intruders: dict[str, Kinematics] = {}
        self.separation = EncounterSeparation(
            self.periods, self.start_s, self.start_s + self.duration_s if self.duration_s > 0 else None,
            SeparationLimits(self.r_min_m, self.nmac_vertical_m, self.los_vertical_m))
        self.tracks: dict[str, list[tuple[float, float, float]]] = {"ownship": []}
        self.advisories: list[dict] = []
        self.finished = False
        self.last_state_monotonic_s = time.monotonic()
        self.own_past_end_monotonic_s: float | None = None  # wall time of the ownship's first state past the end
        self.done = False  # run_node stops spinning once set
        self.last_marker_s = -math.inf
        self.last_status: EncounterStatus | None = None
        self.pub_status = self.create_publisher(EncounterStatus, topics.ENCOUNTER_STATUS, STATUS_QOS)
        self.pub_markers = self.create_publisher(MarkerArray, topics.ENCOUNTER_MARKERS, MARKER_QOS)
        self.create_subscription(AircraftState, topics.OWNSHIP_STATE, self._on_own, STATE_QOS)
        self.create_subscription(AircraftState, topics.INTRUDER_STATES, self._on_intruder, STATE_QOS)
        self.create_subscription(AircraftStateArray, topics.INTRUDER_ARRAY,
                                 lambda arr: [self._on_intruder(m) for m in arr.states], STATE_QOS)
        self.create_subscription(Advisory, topics.ADVISORY, self._on_advisory, ADVISORY_SUB_QOS)
        # on the wall clock: a sim clock stopped at its end must not stop the fallback
        self.create_timer(0.1, self._on_timer, clock=Clock(clock_type=ClockType.STEADY_TIME))

    @staticmethod
    def _kin(msg: AircraftState) -> Kinematics | None:
        vals = (msg.position.x, msg.position.y, msg.heading_rad, msg.ground_speed_mps)
        if not all(math.isfinite(v) for v in vals):
            return None
        known = not msg.altitude_unknown and math.isfinite(msg.position.z) and math.isfinite(msg.vertical_speed_mps)
        return Kinematics(stamp_to_s(msg.header.stamp), *vals, msg.position.z if known else 0.0,
                          msg.vertical_speed_mps if known else 0.0, known)

    def _on_intruder(self, msg: AircraftState) -> None:
        self.last_state_monotonic_s = time.monotonic()
        kin = self._kin(msg)
        if kin is not None and msg.aircraft_id and not self.finished:
            self.intruders[msg.aircraft_id] = kin
            self.separation.offer_intruder(msg.aircraft_id, kin)
            self._finish_when_all_past_end()

    def _on_advisory(self, msg: Advisory) -> None:
        t = stamp_to_s(msg.header.stamp)
        if self.finished or t < self.start_s or (self.advisories and self.advisories[-1]["t_s"] == t):
            return
        if self.duration_s > 0 and t >= self.start_s + self.duration_s - 1e-9:
            return  # an advisory for a period after the encounter's last one
        code = int(msg.code)
        self.advisories.append({"t_s": round(t, 3), "code": code, "valid": bool(msg.valid),
                                "advisory": advisory_label(code, bool(msg.valid)),
                                "reason": msg.reason, "degraded": bool(msg.degraded),
                                "coasted": [tr.aircraft_id for tr in msg.tracks if tr.status == TrackStatus.COASTING],
                                "not_used": {tr.aircraft_id: tr.reason for tr in msg.tracks
                                             if tr.status == TrackStatus.NOT_USED}})
        if len(self.advisories) == 1 and self.last_status is not None:
            # a clock holding at the start waits for this: the advisory stream reaches the monitor
            self.last_status.advisories_received = 1
            self.pub_status.publish(self.last_status)

    def _finish_when_all_past_end(self) -> None:
        """The encounter ends once every aircraft has a state past its end: each stream's
        states of the last period are in (streams arrive in their own order; the timer's
        fallback ends it if one never comes)."""
        end_s = self.start_s + self.duration_s
        if self.finished or self.duration_s <= 0 or self.own is None or self.own.t_s <= end_s + 1e-9:
            return
        if self.own_past_end_monotonic_s is None:
            self.own_past_end_monotonic_s = time.monotonic()
        # no intruder heard yet: its stream may only be late (discovery on a loaded machine);
        # the timer ends the encounter if it stays silent for UNHEARD_INTRUDERS_WAIT_S
        if self.intruders and all(k.t_s > end_s + 1e-9 for k in self.intruders.values()):
            self.finish()

    def _on_own(self, msg: AircraftState) -> None:
        self.last_state_monotonic_s = time.monotonic()
        own = self._kin(msg)
        if own is None or self.finished:
            return
        self.own, self.own_id = own, msg.aircraft_id or "ownship"
        end_s = self.start_s + self.duration_s
        if own.t_s < self.start_s:
            return
        if self.duration_s > 0 and own.t_s > end_s + 1e-9:
            self._finish_when_all_past_end()
            return
        self.separation.offer_ownship(own)
        status = EncounterStatus()
        s_to_stamp(own.t_s, status.header.stamp)
        status.header.frame_id = self.frame_id
        status.ownship_id = self.own_id
        self.tracks["ownship"].append((own.x_m, own.y_m, own.z_m))
        so_far = {}
        for iid, intr in sorted(self.intruders.items()):
            # the exact figures up to now (self.separation); the sample itself only for the
            # instantaneous range and the closest-approach prediction
            fig = so_far[iid] = self.separation.figures(iid, until_s=own.t_s)
            if not math.isfinite(fig.range_m):
                continue  # no state of this intruder in a period the ownship has flown yet
            at = self.separation.intruder_at(iid, own.t_s) or intr.at(own.t_s)
            rng = math.hypot(at.x_m - own.x_m, at.y_m - own.y_m)
            known = at.altitude_known and own.altitude_known
            h = at.z_m - own.z_m if known else 0.0
            self.tracks.setdefault(iid, []).append((at.x_m, at.y_m, at.z_m))
            t_cpa, d_cpa = closest_approach(own, at)
            item = IntruderSeparation(intruder_id=iid, range_m=rng, min_range_m=fig.range_m,
                                      time_to_cpa_s=t_cpa, cpa_distance_m=d_cpa,
                                      vertical_m=h if known else math.nan, min_nmac_range_m=fig.nmac_range_m,
                                      loss_of_separation=rng < self.r_min_m and abs(h) < self.los_vertical_m,
                                      nmac=rng < self.nmac_m and abs(h) < self.nmac_vertical_m)
            status.intruders.append(item)
        measured = [f for f in so_far.values() if math.isfinite(f.range_m)]
        status.min_separation_m = min((f.range_m for f in measured), default=math.inf)
        status.loss_of_separation = any(i.loss_of_separation for i in status.intruders) or any(
            f.loss_of_separation for f in measured)
        status.nmac = min((f.nmac_range_m for f in measured), default=math.inf) < self.nmac_m
        status.advisories_received = len(self.advisories)
        self.pub_status.publish(status)
        self.last_status = status
        if own.t_s - self.last_marker_s >= self.marker_period_s:
            self.last_marker_s = own.t_s
            self.pub_markers.publish(self._markers(own))

    def _marker(self, ns: str, mid: int, mtype: int, rgb, scale: float, stamp) -> Marker:
        m = Marker()
        m.header.frame_id = self.frame_id
        m.header.stamp = stamp
        m.ns, m.id, m.type, m.action = ns, mid, mtype, Marker.ADD
        m.pose.orientation.w = 1.0
        m.scale.x = m.scale.y = m.scale.z = scale
        m.color = ColorRGBA(r=float(rgb[0]), g=float(rgb[1]), b=float(rgb[2]), a=1.0)
        return m

    def _markers(self, own: Kinematics) -> MarkerArray:
        arr = MarkerArray()
        stamp = self.get_clock().now().to_msg()
        s_to_stamp(own.t_s, stamp)
        code = self.advisories[-1]["code"] if self.advisories else COC
        valid = self.advisories[-1]["valid"] if self.advisories else True
        aircraft = [(self.own_id, own, (0.1, 0.3, 0.9))] + [
            (iid, k.at(own.t_s), (0.9, 0.15, 0.15)) for iid, k in sorted(self.intruders.items())]
        for i, (name, kin, rgb) in enumerate(aircraft):
            body = self._marker("aircraft", i, Marker.ARROW, rgb, 60.0, stamp)
            body.scale.x, body.scale.y, body.scale.z = 120.0, 40.0, 40.0
            body.pose.position.x, body.pose.position.y, body.pose.position.z = kin.x_m, kin.y_m, kin.z_m
            body.pose.orientation.z = math.sin(kin.heading_rad / 2.0)
            body.pose.orientation.w = math.cos(kin.heading_rad / 2.0)
            arr.markers.append(body)
            track = self._marker("tracks", i, Marker.LINE_STRIP, rgb, 8.0, stamp)
            track.points = [Point(x=float(x), y=float(y), z=float(z)) for x, y, z in self.tracks.get(
                "ownship" if i == 0 else name, [])[-600:]]
            arr.markers.append(track)
        text = self._marker("advisory", 0, Marker.TEXT_VIEW_FACING, advisory_rgb(code, valid), 80.0, stamp)
        text.pose.position.x, text.pose.position.y, text.pose.position.z = own.x_m, own.y_m + 150.0, own.z_m + 50.0
        text.text = advisory_label(code, valid) + \
            f"  sep {self._overall().range_m:.0f} m"
        arr.markers.append(text)
        return arr

    def _on_timer(self) -> None:
        """The fallback end, for a stream that never brings a state past the end: the clock is
        past the end and no state has come for FALLBACK_QUIET_S of wall time. Not the clock
        alone: a monitor behind on a loaded machine still has the last periods' states in its
        queue when the clock passes the end (at 20x, 2 s of sim time are 0.1 s), and finishing
        then left the closest approach of a head-on encounter unmeasured."""
        if self.finished or self.duration_s <= 0:
            return
        if (now_s(self) >= self.start_s + self.duration_s + 2.0
                and time.monotonic() - self.last_state_monotonic_s >= FALLBACK_QUIET_S):
            self.finish()
        elif (not self.intruders and self.own_past_end_monotonic_s is not None
              and time.monotonic() - self.own_past_end_monotonic_s >= UNHEARD_INTRUDERS_WAIT_S):
            self.finish()  # an encounter without a single intruder state, the ownship past its end

    def _overall(self) -> SeparationFigures:
        out = SeparationFigures()
        for iid in self.separation.measured_ids():
            out = out.merged(self.separation.figures(iid))
        return out

    def summary(self) -> dict:
        codes = np.array([a["code"] for a in self.advisories if a["valid"] and a["code"] < NUM_ACTIONS],
                         dtype=np.int64)
        stats = alert_statistics(codes)  # the evaluator's definitions
        per = {iid: self.separation.figures(iid) for iid in self.separation.measured_ids()}
        overall = self._overall()
        finite = lambda v: round(v, 2) if math.isfinite(v) else None  # noqa: E731
        return {
            "scenario": self.scenario,
            "min_separation_m": {k: round(f.range_m, 2) for k, f in per.items()},
            "overall_min_separation_m": finite(overall.range_m),
            "min_nmac_range_m": {k: finite(f.nmac_range_m) for k, f in per.items()},
            "min_vertical_separation_m": {k: round(f.vertical_m, 2) for k, f in per.items()},
            "loss_of_separation": overall.loss_of_separation,
            "nmac": overall.nmac_range_m < self.nmac_m,
            "advisories_issued": len(self.advisories),
            "invalid_advisories": sum(1 for a in self.advisories if not a["valid"]),
            "degraded_advisories": sum(1 for a in self.advisories if a["valid"] and a.get("degraded")),
            "coasted_advisories": sum(1 for a in self.advisories if a.get("coasted")),
            "alert_onsets": int(stats["onsets"][0]),
            "alert_periods": int(stats["alert_periods"][0]),
            "reversals": int(stats["reversals"][0]),
            "advisories": self.advisories,
        }

    def finish(self, interrupted: bool = False) -> None:
        """End the encounter: the summary (JSON at summary_path) and its log line. Stopped
        before the encounter's end, the summary says complete: false and the log says so."""
        if self.finished:
            return
        self.finished = True
        interrupted = interrupted and self.duration_s > 0  # no duration: the encounter lasts until shutdown
        summary = self.summary()
        summary["complete"] = not interrupted
        if interrupted:
            t = now_s(self)
            summary["interrupted_at_s"] = round(t, 3)
            self.get_logger().warn(f"encounter interrupted at t = {t:.1f} s, before its end "
                                   f"({self.start_s + self.duration_s:.1f} s): the summary is incomplete")
        if self.summary_path:
            path = Path(self.summary_path)
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_name(path.name + ".tmp")
            tmp.write_text(json.dumps(summary, indent=2))
            tmp.replace(path)
        if interrupted:
            return
        seps = ", ".join(f"{k} {v:.0f} m" for k, v in summary["min_separation_m"].items())
        self.get_logger().info(
            f"encounter ended: scenario {summary['scenario']}: minimum separation {seps}; NMAC "
            f"{'YES' if summary['nmac'] else 'no'}, loss of separation {'yes' if summary['loss_of_separation'] else 'no'}; "
            f"{summary['alert_onsets']} alert(s) over {summary['alert_periods']} period(s), {summary['reversals']} "
            f"reversal(s), {summary['invalid_advisories']} invalid")
        if self.exit_when_done:
            self.done = True


def main(args=None) -> int:
    return run_node(EncounterMonitor, args, on_shutdown=lambda node: node.finish(interrupted=True))


if __name__ == "__main__":
    raise SystemExit(main())
