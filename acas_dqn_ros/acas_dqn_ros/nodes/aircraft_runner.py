"""Flying aircraft period by period on the ROS clock: the one loop of ownship_dynamics and
intruder_sim.

The encounter starts at encounter_start_s (a period boundary), or, with 0, at the start of
the period in progress at the first clock reading. Each tick advances the aircraft to the
clock's time; every period boundary crossed on the way ends the period of every aircraft
(`end_period`) and publishes the states at the boundary at once (they complete the
advisory node's cycle); then the states at the tick's time are published. While the sim
clock holds at the start, the initial states are repeated on the wall clock, so a
subscriber that matches late still gets the state that opens the first cycle.
"""
from __future__ import annotations

from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from ..common import StartupError, now_s, reject_runtime_changes
from ..core.timing import EPS_S
from ._model_params import declare_flight

INITIAL_REPEAT_S = 0.2
"""Wall-clock seconds between repeats of the initial states while the clock holds."""
MAX_CATCH_UP_PERIODS = 10_000
"""A clock further than this many periods past the encounter's start is not the encounter's
clock (a node started on wall time with a sim-time start): the node stops saying so instead of
flying every period since 1970."""


class AircraftRunner(Node):
    """Base of the nodes that fly aircraft; subclasses say what they fly and publish."""

    noise_name = "noise"

    def __init__(self, name: str):
        super().__init__(name)
        try:
            self.model, self.scenario, self.seed = declare_flight(self, self.noise_name)
            self.declare_own_parameters()
        except (ValueError, FileNotFoundError) as exc:
            raise StartupError(f"{name}: {exc}") from exc
        reject_runtime_changes(self)
        self.started = False
        self.period_start_s = self.start_s
        if self.start_s > 0.0:
            self._start(self.start_s)
        self.create_streams()
        self.create_timer(1.0 / self.rate_hz, self._on_timer)
        self.create_timer(INITIAL_REPEAT_S, self._repeat_initial, clock=Clock(clock_type=ClockType.STEADY_TIME))

    # what a subclass provides
    def declare_own_parameters(self) -> None:
        """Parameters beyond the shared flight ones."""

    def create_streams(self) -> None:
        raise NotImplementedError

    def start_aircraft(self, t_s: float) -> None:
        """Create the aircraft at their scenario start positions at time t_s."""
        raise NotImplementedError

    def end_period(self) -> None:
        """Fly every aircraft to the end of the current period (turn, speed step)."""
        raise NotImplementedError

    def publish_at(self, t_s: float) -> None:
        """Publish every aircraft's state at t_s (inside the current period)."""
        raise NotImplementedError

    # the loop
    def _start(self, t_s: float) -> None:
        self.start_s = self.period_start_s = t_s
        self.start_aircraft(t_s)
        self.started = True

    def advance_to(self, t_s: float, publish: bool = True) -> None:
        """End every period whose end is at or before t_s, publishing the boundary states."""
        while t_s >= (boundary := self.periods.next_boundary_after(self.period_start_s)) - EPS_S:
            self.end_period()
            self.period_start_s = boundary
            if publish:
                self.publish_at(self.period_start_s)

    def _repeat_initial(self) -> None:
        if self.started and abs(now_s(self) - self.start_s) < EPS_S:
            self.publish_at(self.start_s)

    def _on_timer(self) -> None:
        now = now_s(self)
        if not self.started and now > 0.0:
            self._start(self.periods.period_start_at(now))
        if not self.started or now < self.start_s:
            return
        if now - self.period_start_s > MAX_CATCH_UP_PERIODS * self.periods.period_s:
            raise StartupError(
                f"{self.get_name()}: the clock reads {now:.1f} s, {now - self.start_s:.3g} s after the encounter's "
                f"start ({self.start_s:g} s): run it on the simulation clock (use_sim_time:=true with a /clock, as "
                "acas-sim and the launch file do) or start the encounter now (encounter_start_s:=0.0)")
        self.advance_to(now)
        self.publish_at(now)
