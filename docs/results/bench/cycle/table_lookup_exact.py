"""Score-table lookups of this code against an older table.py (argv[1], e.g. `git show 3539f0f:acas_dqn_ros/acas_dqn_ros/core/table.py > /tmp/table_old.py`): the same bits on every shipped table, with NaN, inf and out-of-box states, and the time of a 10-state lookup each way."""
import importlib.util, sys, time, numpy as np
sys.path.insert(0, "acas_dqn_ros")
import acas_dqn_ros.core.table as new
spec = importlib.util.spec_from_file_location("acas_dqn_ros.core.table_old", sys.argv[1])
old = importlib.util.module_from_spec(spec); sys.modules[spec.name] = old; spec.loader.exec_module(old)
from acas_dqn_ros.core.policy import default_table_path
rng = np.random.default_rng(3)
for name in ["paper", "coherent", "coherent_slow", "coherent_fast"]:
    tn = new.load_table(default_table_path(name)); to = old.load_table(default_table_path(name))
    mc = tn.model_config
    for M in (1, 7, 40, 5000):
        s = np.stack([rng.uniform(-100, 9000, M), rng.uniform(-4, 4, M), rng.uniform(-4, 4, M), rng.uniform(5, 35, M),
                      rng.uniform(-5, 90, M)], -1)
        s[rng.random(s.shape) < 0.02] = np.nan
        s[rng.random(s.shape) < 0.01] = np.inf
        tau = rng.uniform(-5, 60, M); tau[rng.random(M) < 0.05] = np.nan
        for args in ((s,), (s, tau), (s, 3.0)):
            a, b = tn.lookup(*args), to.lookup(*args)
            assert a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b, equal_nan=True), (name, M, np.nanmax(abs(a-b)))
        ia, wa = tn.grid.weights(new.states_to_grid_points(s)); ib, wb = to.grid.weights(old.states_to_grid_points(s))
        assert np.array_equal(ia, ib) and np.array_equal(wa, wb)
    s = s[:10]; tau = tau[:10]
    for t, lab in ((to, "old"), (tn, "new"), (to, "old"), (tn, "new")):
        ts = []
        for _ in range(2000):
            t0 = time.perf_counter(); t.lookup(s, tau); ts.append(time.perf_counter() - t0)
        print(name, lab, f"{np.median(ts)*1e6:.1f} us")
print("bit-identical")
