#!/bin/bash
# fitcam.sh CASE CAMERA MASS
nice -n 5 ${PYTHON:-python} -m swingspring_mj fit ${RUNS:-/tmp/labaudit/runs}/$1/clip.csv --mass $3 --gravity 9.81 --camera-position=$2 --json > ${RUNS:-/tmp/labaudit/runs}/$1/fit_cam.json 2> ${RUNS:-/tmp/labaudit/runs}/$1/fit_cam.err
${PYTHON:-python} - $1 <<'PY'
import json, sys, math
sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parent))
from exp import CASES
from swingspring_mj.analysis.make_tracked_sample import lab_spring
c = CASES[sys.argv[1]]
p = lab_spring(l=c["l"], detuning=c["detuning"], m=c["m"])
f = json.load(open(f"/tmp/labaudit/runs/{sys.argv[1]}/fit_cam.json"))
out = []
for key, tv in (("swing_frequency_hz", p.omega_R/2/math.pi), ("bounce_frequency_hz", p.omega_Z/2/math.pi), ("tuning_ratio", p.tuning), ("spring_damping_n_s_per_m", 0), ("linear_drag_n_s_per_m", 0)):
    ci = f[key + "_ci95"]; hw = (ci[1]-ci[0])/2
    out.append(f"{key.split('_')[0]} {f[key]:.7g}+-{hw:.2g} ({(f[key]-tv)/hw:+.2f})")
print(sys.argv[1], " | ".join(out), "| rms", round(f["residual_rms_m"]*1e3, 3), "noise", round(f["noise_m"]*1e3, 3), f["reaches_noise"])
PY
