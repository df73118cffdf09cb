"""The advisory cycle's cost hot and after an idle wait, in one process (no DDS): the shipped
default (network + bands) against 20 drone-band intruders, as acas-bench-ros feeds it.
usage: python cold_cycle.py [N_INTRUDERS]   (prints p50 ms per mode, twice)
hot: cycles back to back; idle 100 ms: the node's life at acas-bench-ros's 10 Hz; spin 1 ms
after the idle: a busy CPU before the cycle (tells a cold cache from a slow clock); second:
a cycle right after the first one that followed the idle wait."""
import math, sys, time
import numpy as np
from acas_dqn_ros.core.advisor import Advisor
from acas_dqn_ros.core.cycle import AdvisoryCycle, CycleLimits, StateReport
from acas_dqn_ros.core.policy import default_policy_path, envelope_band_paths, load_policy_file, with_bands
from acas_dqn_ros.core.timing import PeriodClock

N = int(sys.argv[1]) if len(sys.argv) > 1 else 20
main = load_policy_file(default_policy_path("dqn", "coherent"), "dqn")
cycle = AdvisoryCycle(Advisor(with_bands(main, envelope_band_paths("coherent"))),
                      PeriodClock(main.model_config.dt_s), CycleLimits())
t = [10.0]


def feed_and_step(wait: str = "") -> float:
    now = t[0]
    cycle.offer_ownship(StateReport("ownship", now, "map", 0.0, 0.0, 0.0, 15.0), now)
    for i in range(N):
        a = 2 * math.pi * i / N
        cycle.offer_intruder(StateReport(f"intruder_{i}", now, "map", 2000 * math.cos(a), 2000 * math.sin(a),
                                         a + math.pi, 15.0), now)
    if wait:
        time.sleep(0.1)
    if wait == "spin":
        end = time.perf_counter() + 0.001
        while time.perf_counter() < end:
            pass
    t0 = time.perf_counter()
    result = cycle.step(now)
    spent = time.perf_counter() - t0
    assert result is not None and result.valid
    t[0] += 5.0
    return spent


for _ in range(2):
    for mode in ("hot", "idle 100 ms", "idle 100 ms + spin 1 ms", "second after idle"):
        times = []
        for _ in range(120):
            if mode == "hot":
                times.append(feed_and_step())
            elif mode == "second after idle":
                feed_and_step("idle")
                times.append(feed_and_step())
            else:
                times.append(feed_and_step("spin" if "spin" in mode else "idle"))
        print(f"N={N} {mode:<24} p50 {np.median(times[20:]) * 1e3:.3f} ms", flush=True)
