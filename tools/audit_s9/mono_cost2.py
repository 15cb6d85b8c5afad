import time
from swingspring_mj.analysis import monodromy as mono
est = mono.estimate_cost(points=12, engine="mujoco", duration_cycles=2.5)
t0 = time.process_time(); w0 = time.perf_counter()
res = mono.compute(points=12, engine="mujoco", duration_cycles=2.5, workers=1, paths=False, allow_long=True)
print("est", est, "cpu", time.process_time() - t0, "wall", time.perf_counter() - w0, res.timings_s)
print([l.change_deg for l in res.loops.values()])
