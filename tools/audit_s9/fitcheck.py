import sys, math, warnings, json
import numpy as np
sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parent))
from exp import CASES, truth_run
from swingspring_mj.fit._fit import fit_clip
from swingspring_mj.analysis import synth_video as sv
from scipy.interpolate import CubicHermiteSpline
case = sys.argv[1]; mode = sys.argv[2]; seed = int(sys.argv[3]) if len(sys.argv) > 3 else 0
c = CASES[case]
params, st, run = truth_run(c, c["duration"] + 2.0)
t = sv.frame_times(c["duration"], c["fps"], c["jitter"])
w = CubicHermiteSpline(run.t, run.pos, run.vel)(t)
rng = np.random.default_rng(seed)
noise = float(sys.argv[4]) if len(sys.argv) > 4 else 2.8e-4
if mode == "true":
    x, y = w[:, 0], w[:, 1]
elif mode in ("obl", "obl_cam"):
    kind, kw = c["cam"]
    C = sv.oblique_camera(**kw).centre
    sc = C[2] / (C[2] - w[:, 2])
    x, y = C[0] + (w[:, 0] - C[0]) * sc, C[1] + (w[:, 1] - C[1]) * sc
elif mode in ("persp", "persp_cam"):
    D = c["cam"][1]["distance"]
    x, y = w[:, 0] * D / (D + w[:, 2]), w[:, 1] * D / (D + w[:, 2])
x = x + rng.normal(0, noise, x.size); y = y + rng.normal(0, noise, x.size)
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    cam_arg = [0.0, 0.0, -c["cam"][1]["distance"]] if mode == "persp_cam" else None
    if mode == "obl_cam":
        cam_arg = list(C)
    r = fit_clip(t, x, y, mass=c["m"], gravity=params.g, compare=False, camera_m=cam_arg)
fr, fz = params.omega_R / 2 / math.pi, params.omega_Z / 2 / math.pi
for name, v, ci, tv in (("f_R", r.swing_frequency_hz, r.swing_frequency_hz_ci95, fr), ("f_Z", r.bounce_frequency_hz, r.bounce_frequency_hz_ci95, fz), ("tuning", r.tuning_ratio, r.tuning_ratio_ci95, params.tuning), ("damp", r.spring_damping_n_s_per_m, r.spring_damping_n_s_per_m_ci95, 0.0), ("drag", r.linear_drag_n_s_per_m, r.linear_drag_n_s_per_m_ci95, 0.0)):
    hw = 0.5 * (ci[1] - ci[0])
    print(f"{mode} {name:7s} truth {tv:.7g} fit {v:.7g} hw {hw:.3g} err/hw {(v - tv) / hw:+.2f}")
print(mode, "rms", r.residual_rms_m, "noise", r.noise_m, r.reaches_noise, r.windows, r.window_s)
