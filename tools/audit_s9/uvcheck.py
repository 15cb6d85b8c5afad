import sys, warnings
from types import SimpleNamespace
import numpy as np, cv2
sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parent))
from exp import CASES, truth_run
from swingspring_mj.analysis import synth_video as sv
from swingspring_mj.measure._tracked import measure_arrays
from swingspring_mj.measure._tabular import read_any
case = sys.argv[1]
c = CASES[case]; kind, kw = c["cam"]
cam = sv.oblique_camera(**kw)
params, st, run = truth_run(c, c["duration"] + 2)
rng = np.random.default_rng(7)
n = round(c["duration"] * c["fps"])
hide = rng.random(n) < c["drop"]
if c["drop"]:
    hide[n // 3 : n // 3 + int(1.5 * c["fps"])] = True
gs = 0.05 if c["l"] >= 0.4 else 0.03
grid = np.array([[x, y, 0.0] for y in (-gs, 0, gs) for x in (-gs, 0, gs)])
uvp = cam.project(grid) + rng.normal(0.0, 0.5, (len(grid), 2))
t = sv.frame_times(c["duration"], c["fps"], c["jitter"])
from scipy.interpolate import CubicHermiteSpline
w = CubicHermiteSpline(run.t, run.pos, run.vel)(t)
uv = cam.project(w)
def meas(H, uvs, sel):
    p = cv2.perspectiveTransform(uvs.reshape(-1, 1, 2), H).reshape(-1, 2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m = measure_arrays(t[sel], p[sel, 0], p[sel, 1])
    return m.precession_per_cycle_deg, m.precession_per_cycle_stderr_deg
Hn, _ = cv2.findHomography(uvp, grid[:, :2], 0)
He, _ = cv2.findHomography(cam.project(grid), grid[:, :2], 0)
vis = ~hide
noise = rng.normal(0, 0.19, uv.shape)
print("true uv, exact H      ", meas(He, uv + noise, vis))
print("true uv, clicked H    ", meas(Hn, uv + noise, vis))
tr = read_any(f"/tmp/labaudit/runs/{case}/clip.csv")
import csv
rows = np.genfromtxt(f"/tmp/labaudit/runs/{case}/clip.csv", delimiter=",", comments="#", skip_header=3)
tt, uu, vv = rows[:, 0], rows[:, 3], rows[:, 4]
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    pe = cv2.perspectiveTransform(np.column_stack([uu, vv]).reshape(-1, 1, 2), He).reshape(-1, 2)
    m = measure_arrays(tt, pe[:, 0], pe[:, 1])
print("tracked uv, exact H   ", m.precession_per_cycle_deg, m.precession_per_cycle_stderr_deg)
# tracked minus true uv at the same times
idx = np.searchsorted(t, tt - 1e-4)
d = np.column_stack([uu, vv]) - uv[idx]
print("tracked - true uv: mean", d.mean(0), "rms", d.std(0))
# correlation of the offset with the position relative to the pivot image
piv = cam.project(np.array([[0, 0, params.l]]))[0]
rel = uv[idx] - piv
A = np.column_stack([rel, np.ones(len(rel))])
coef_u, *_ = np.linalg.lstsq(A, d[:, 0], rcond=None)
coef_v, *_ = np.linalg.lstsq(A, d[:, 1], rcond=None)
print("offset u ~", coef_u, " v ~", coef_v)
