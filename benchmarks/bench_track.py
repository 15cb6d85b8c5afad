"""Benchmark of ``swingspring track``: frames per second on one core for a 960x720 H.264 clip
(issue 21 target: at least 300) and the peak memory for a 10-minute clip (target: under 300 MB).

    nice -n 5 python benchmarks/bench_track.py [--seconds 20] [--minutes 10] [--json out.json]

1. Draws a ``--seconds`` clip (default 20 s, 600 frames) of the lab spring with the OpenCV
   renderer (:mod:`swingspring_mj.analysis.synth_video`: floor camera, 30 fps, H.264 crf 23,
   motion blur, noise) in a temporary folder.
2. Tracks it in this process with one decoder thread and ``cv2.setNumThreads(1)`` (one core),
   twice; prints the better rate in frames per CPU second (decoding included, the colour
   choice's extra decoding of the first 3 s included). CPU time, not wall time, so a shared
   machine gives the figure of one free core.
3. Loops the clip into a ``--minutes`` clip (ffmpeg stream copy, no re-encoding) and tracks it
   with ``swingspring track`` in a fresh process; prints that process's peak resident memory
   (``VmHWM``, Linux).
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _render(folder: Path, seconds: float) -> Path:
    from swingspring_mj.analysis import synth_video as sv
    from swingspring_mj.analysis.make_tracked_sample import clean_run, lab_spring, lab_state

    params = lab_spring()
    run = clean_run(params, lab_state(params), seconds + 2.0)
    cam = sv.floor_camera(960, 720, distance=0.9, hfov_deg=40.0)
    path = folder / "clip.mp4"
    sv.render_clip(
        run, cam, path, duration=seconds, jitter=0.1, ball=sv.Ball(colour=(60, 210, 235))
    )
    return path


def _track_rate(path: Path) -> tuple[float, int]:
    import cv2

    from swingspring_mj.video._mapping import pixel_map
    from swingspring_mj.video._reader import VideoReader
    from swingspring_mj.video._track import track_video

    cv2.setNumThreads(1)
    reader = VideoReader(path, threads=1)
    pm = pixel_map(width=reader.width, height=reader.height, scale=6.8e-4, view="up")
    start = time.process_time()  # CPU time of this one thread: the rate of one free core
    result = track_video(reader, pm)
    cpu = time.process_time() - start
    return result.frames_read / cpu, result.frames_found


def _loop(path: Path, minutes: float) -> Path:
    import imageio_ffmpeg

    out = path.with_name("long.mp4")
    clip_s = 0.0
    import cv2

    cap = cv2.VideoCapture(str(path))
    clip_s = cap.get(cv2.CAP_PROP_FRAME_COUNT) / cap.get(cv2.CAP_PROP_FPS)
    cap.release()
    loops = max(0, math.ceil(60.0 * minutes / clip_s) - 1)
    subprocess.run(
        [
            imageio_ffmpeg.get_ffmpeg_exe(),
            "-loglevel",
            "error",
            "-y",
            "-stream_loop",
            str(loops),
            "-i",
            str(path),
            "-c",
            "copy",
            "-t",
            f"{60.0 * minutes:g}",
            str(out),
        ],
        check=True,
    )
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=20.0, help="clip for the rate, s (20)")
    ap.add_argument("--minutes", type=float, default=10.0, help="clip for the memory, min (10)")
    ap.add_argument("--json", metavar="FILE", help="write the figures as JSON")
    args = ap.parse_args(argv)
    out: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        t0 = time.perf_counter()
        clip = _render(folder, args.seconds)
        print(f"rendered {args.seconds:g} s of 960x720 in {time.perf_counter() - t0:.1f} s")
        rates = [_track_rate(clip) for _ in range(2)]
        out["frames_per_s_one_core"] = max(r for r, _ in rates)
        print(
            f"tracking      {out['frames_per_s_one_core']:.0f} frames per CPU second (one core, "
            f"960x720, H.264 decoding included; {rates[0][1]} frames found)"
        )
        long = _loop(clip, args.minutes)
        # the child reports its own peak, VmHWM of its address space: ru_maxrss would count the
        # ffmpeg encoder (RUSAGE_CHILDREN) or this process's memory at the fork (Linux keeps it
        # across exec)
        code = (
            "import sys; from swingspring_mj.cli import main; "
            "status = main(sys.argv[1:]); "
            "hwm = [ln for ln in open('/proc/self/status') if ln.startswith('VmHWM')]; "
            "print(hwm[0].split()[1], file=sys.stderr); "
            "sys.exit(status)"
        )
        t0 = time.perf_counter()
        proc = subprocess.run(
            [sys.executable, "-c", code, "track", str(long), "--out", str(folder / "long.csv"),
             "--scale", "6.8e-4", "--view", "up", "--threads", "1"],
            check=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
        )  # fmt: skip
        wall = time.perf_counter() - t0
        out["peak_memory_mb_10min"] = int(proc.stderr.strip().splitlines()[-1]) / 1024.0
        out["wall_s_10min"] = wall
        print(
            f"{args.minutes:g}-minute clip: peak memory {out['peak_memory_mb_10min']:.0f} MB "
            f"(swingspring track process), {wall:.0f} s wall"
        )
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
