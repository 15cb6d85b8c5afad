"""MuJoCo lab-camera case: swingspring render --camera oblique (damped spring) -> track ->
measure -> fit, against the truth files and the spring's known parameters."""

from __future__ import annotations

import json
import math
import sys
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parent))
from exp import cli  # noqa: E402

from swingspring_mj import SpringParams, measure_precession, simulate  # noqa: E402
from swingspring_mj.core._state import InitialState  # noqa: E402
from swingspring_mj.measure._tracked import measure_arrays  # noqa: E402

out = Path("/tmp/labaudit/runs/mujoco_damped")
out.mkdir(parents=True, exist_ok=True)
m, l, g = 0.15, 0.45, 9.81
k = 4 * m * g / l * 1.015**2
damp = 4e-4
ic = [0.018, 0.0, 0.036, 0.0, 0.3 * math.sqrt(g / l) * 0.018, 0.0]
dur = float(sys.argv[1]) if len(sys.argv) > 1 else 120.0
video = out / "mj.mp4"
spring = ["--mass", f"{m:g}", "--length", f"{l:g}", "--gravity", f"{g:g}", "--stiffness",
          f"{k:.10g}", "--damping", f"{damp:g}"]
if not video.exists():
    cli("render", "--camera", "oblique", "--elevation", "40", "--distance", "0.9",
        "--azimuth", "-120", "--width", "400", "--height", "300", "--fps", "20",
        "--quality", "low", "--plane-noise", "0.5", "--noise", "2", "--duration", f"{dur:g}", "--ic", *map(str, ic), *spring,
        "--out", str(video), "--force")
csv = out / "clip.csv"
r = cli("track", str(video), "--out", str(csv), "--force", "--plane-points",
        str(out / "mj.plane.csv"), "--json")
tr = json.loads(r.stdout)["track"]
print({kk: tr[kk] for kk in ("frames_read", "frames_found", "frames_rejected", "pixel_noise_px",
                             "reprojection_rms_px")})
from swingspring_mj.measure._tabular import read_any  # noqa: E402
truth = read_any(out / "mj.truth.csv")
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    tm = measure_arrays(truth.t, truth.pos[:, 0], truth.pos[:, 1])
mr = json.loads(cli("measure", str(csv), "--json").stdout)
print("measure", mr["precession_per_cycle_deg"], "+-", mr["precession_per_cycle_stderr_deg"],
      "truth frames", tm.precession_per_cycle_deg, "z",
      (mr["precession_per_cycle_deg"] - tm.precession_per_cycle_deg)
      / mr["precession_per_cycle_stderr_deg"])
print("period", mr["modulation_period_s"], "+-", mr["modulation_period_stderr_s"], "truth",
      tm.modulation_period_s, "z", (mr["modulation_period_s"] - tm.modulation_period_s)
      / mr["modulation_period_stderr_s"])
print("measure warnings", mr["warnings"])
tj = json.loads((out / "mj.truth.json").read_text())
print("truth json keys", list(tj), list(tj.get("camera", {})))
pos = tj["camera"]["position_m"]; rest = tj["rest_position_m"]; print("rest", rest)
camarg = f"--camera-position={pos[0] - rest[0]:.5f},{pos[1] - rest[1]:.5f},{pos[2] - rest[2]:.5f}"
print("camera", camarg)
for extra in ([], [camarg]):
  f = json.loads(cli("fit", str(csv), "--mass", f"{m:g}", "--gravity", f"{g:g}", "--json", *extra).stdout)
  print("=== fit", extra)
  p = SpringParams(m=m, l=l, g=g, k=k)
  for name, key, tv in (("f_R", "swing_frequency_hz", p.omega_R / 2 / math.pi),
                        ("f_Z", "bounce_frequency_hz", p.omega_Z / 2 / math.pi),
                        ("tuning", "tuning_ratio", p.tuning),
                        ("spring damping", "spring_damping_n_s_per_m", damp),
                        ("linear drag", "linear_drag_n_s_per_m", 0.0)):
      ci = f[key + "_ci95"]
      hw = 0.5 * (ci[1] - ci[0])
      print(f"{name:15s} truth {tv:.7g} fit {f[key]:.7g} +- {hw:.3g} (95%) "
            f"err/hw {(f[key] - tv) / hw:+.2f}")
  print("length", f["length_m"], l, "k", f["stiffness_n_per_m"], k)
  print("fit", f["status"], f["reaches_noise"], f["residual_rms_m"], f["noise_m"], f["warnings"])
  print("precessions", f["precession_per_cycle_deg"], f["model_precession_per_cycle_deg"],
        f["model_precession_per_cycle_stderr_deg"], f["theory_precession_per_cycle_deg"])
(out / "result.json").write_text(json.dumps({"measure": mr, "fit": f}, indent=1))
