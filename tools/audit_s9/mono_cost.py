import time, sys
from swingspring_mj.analysis import monodromy as mono
for cyc in (2.5,):
    est = mono.estimate_cost(points=12, engine="exact", duration_cycles=cyc)
    t0 = time.process_time(); w0 = time.perf_counter()
    res = mono.compute(points=12, engine="exact", duration_cycles=cyc, workers=1, paths=False, allow_long=True)
    print("cycles", cyc, "est", est, "cpu", time.process_time() - t0, "wall", time.perf_counter() - w0, res.timings_s)
