import sys, json, subprocess
import numpy as np
sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parent))
from exp import CASES
from swingspring_mj.analysis import synth_video as sv
case = sys.argv[1]; noise = float(sys.argv[2]); spacing = float(sys.argv[3]); seed = int(sys.argv[4])
c = CASES[case]; kind, kw = c["cam"]
cam = sv.oblique_camera(**kw)
out = f"/tmp/labaudit/runs/{case}"
grid = np.array([[x, y, 0.0] for y in (-spacing, 0, spacing) for x in (-spacing, 0, spacing)])
rng = np.random.default_rng(seed)
uv = cam.project(grid) + rng.normal(0.0, noise, (len(grid), 2))
pts = f"{out}/plane_{noise}_{spacing}_{seed}.csv"
open(pts, "w").write("u,v,x,y\n" + "".join(f"{a:.3f},{b:.3f},{p[0]:g},{p[1]:g}\n" for (a, b), p in zip(uv, grid)))
csv = f"{out}/clip_{noise}_{spacing}_{seed}.csv"
subprocess.run(["nice", "-n", "5", sys.executable, "-m", "swingspring_mj", "track", f"{out}/clip.mp4", "--out", csv, "--force", "--plane-points", pts], check=True, capture_output=True)
m = json.loads(subprocess.run(["nice", "-n", "5", sys.executable, "-m", "swingspring_mj", "measure", csv, "--json"], capture_output=True, text=True).stdout)
print(noise, spacing, seed, m["precession_per_cycle_deg"], m["precession_per_cycle_stderr_deg"], (m["precession_per_cycle_deg"] - 13.94667) / m["precession_per_cycle_stderr_deg"])
