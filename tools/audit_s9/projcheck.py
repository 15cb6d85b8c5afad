import sys, warnings
import numpy as np
sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parent))
from exp import CASES, truth_run
from swingspring_mj.analysis import synth_video as sv
from swingspring_mj.measure._tracked import measure_arrays
from scipy.interpolate import CubicHermiteSpline
case = sys.argv[1]
c = CASES[case]; kind, kw = c["cam"]
cam = sv.oblique_camera(**kw) if kind == "oblique" else sv.floor_camera(**kw)
params, st, run = truth_run(c, c["duration"] + 2)
t = sv.frame_times(c["duration"], c["fps"], c["jitter"])
w = CubicHermiteSpline(run.t, run.pos, run.vel)(t)
C = cam.centre
s = C[2] / (C[2] - w[:, 2])
proj = C[None, :2] + (w[:, :2] - C[None, :2]) * s[:, None]
leak_only = w[:, :2] + (-C[None, :2]) * (w[:, 2] / (C[2] - w[:, 2]))[:, None]
mag_only = w[:, :2] * s[:, None]
for name, xy in (("true", w[:, :2]), ("projected", proj), ("leak only", leak_only), ("magnification only", mag_only)):
    zs = []
    for seed in range(int(sys.argv[2]) if len(sys.argv) > 2 else 1):
        rng = np.random.default_rng(seed)
        keep = rng.random(t.size) >= c["drop"]
        xy2 = xy + rng.normal(0, 4e-4, xy.shape)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            m = measure_arrays(t[keep], xy2[keep, 0], xy2[keep, 1])
        zs.append((m.precession_per_cycle_deg, m.precession_per_cycle_stderr_deg))
    zs = np.array(zs)
    print(f"{name:20s} step {zs[:,0].mean():.4f} (sd {zs[:,0].std():.4f}) stated {zs[:,1].mean():.4f}")
print("camera centre", C)
