"""Hostile inputs, session 8: ``track`` and ``calibrate`` given absurd options, images and
videos; the outputs beside ``--out`` (``--plot``, ``--save-model``, ``--overlay``,
``--write-sample``) named by their own flag; the Python API given the wrong types where a user
would plausibly pass them. Each is a one-line refusal naming the value, never a traceback, a
file left behind or the user's own file overwritten."""

from __future__ import annotations

import math

import numpy as np
import pytest
from cli_refusal import refusal as _refusal

import swingspring_mj as ss
from swingspring_mj.cli import main
from swingspring_mj.measure import _tabular

cv2 = pytest.importorskip("cv2")

BACKGROUND = 30  # grey level of the synthetic clips' background (BGR 30,30,30)


@pytest.fixture(scope="module")
def clip(tmp_path_factory):
    """A 3 s, 64x48 px clip of a yellow disc swinging left and right on a grey background."""
    path = tmp_path_factory.mktemp("clip") / "swing.mp4"
    w = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), 30, (64, 48))
    for i in range(90):
        frame = np.full((48, 64, 3), BACKGROUND, np.uint8)
        cx = int(32 + 16 * math.sin(2 * math.pi * i / 30))
        cv2.circle(frame, (cx, 24), 4, (60, 210, 235), -1)
        w.write(frame)
    w.release()
    return path


# ------------------------------------------------ 1. the outputs beside --out, by their own flag
# each was refused with "(set with --out)", a flag the command may not even have
@pytest.mark.parametrize(
    "argv, flag",
    [
        (["measure", "missing.csv", "--plot", "{dir}"], "--plot"),
        (["measure", "--write-sample", "{dir}"], "--write-sample"),
        (["compare", "--plot", "{dir}/figure.txt"], "--plot"),
        (["fit", "missing.csv", "--save-model", "{dir}/model.json"], "--save-model"),
    ],
)
def test_a_second_output_is_named_by_its_own_flag(capsys, tmp_path, argv, flag):
    if argv[0] == "fit":
        pytest.importorskip("mujoco.sysid")
    err = _refusal(capsys, [a.format(dir=tmp_path) for a in argv], f"(set with {flag})")
    assert "--out" not in err


def test_the_overlay_is_named_and_never_the_video_itself(capsys, tmp_path, clip):
    out = tmp_path / "path.csv"
    _refusal(capsys, ["track", clip, "--out", out, "--overlay", tmp_path], "(set with --overlay)")
    # with --force the overlay replaced the clip being tracked (the user's only copy)
    before = clip.read_bytes()
    _refusal(
        capsys,
        ["track", clip, "--out", out, "--overlay", clip, "--force"],
        "is the video being tracked",
    )
    assert clip.read_bytes() == before and not out.exists()


# ------------------------------------------------------------------------ 2. track's options
@pytest.mark.parametrize("scale", ["1e300", "1e-320", "5"])
def test_an_absurd_scale_is_refused_with_the_views_width(capsys, tmp_path, clip, scale):
    out = tmp_path / "p.csv"
    argv = ["track", clip, "--out", out, "--scale", scale, "--view", "down"]
    _refusal(capsys, argv, f"scale = {float(scale)!r}", "64 px wide view", "(set with --scale)")
    assert not out.exists()


def test_an_end_before_the_clip_starts_is_refused_up_front(capsys, tmp_path, clip):
    # was "no frame lies between ... (the clip has 1 frames)", of a 90-frame clip
    _refusal(
        capsys,
        ["track", clip, "--out", tmp_path / "p.csv", "--end", "-0.5"],
        "end = -0.5 s is not after start = 0 s",
    )


def test_a_colour_of_the_background_is_not_taken_for_the_bob(capsys, tmp_path, clip):
    # the whole background was "the bob, found in 90 of 90 frames" at the frame's centre
    out = tmp_path / "p.csv"
    grey = f"{BACKGROUND},{BACKGROUND},{BACKGROUND}"
    _refusal(
        capsys,
        ["track", clip, "--out", out, "--bob-color", grey],
        "found in none of the 90 frames",
        "the background, not the bob",
    )
    assert not out.exists()


# ------------------------------------------------------------------------------ 3. calibrate
def _board(shift: int) -> np.ndarray:
    """A 10x7-square board (9x6 inner corners) facing the camera, shifted ``shift`` px."""
    img = np.full((240, 320), 255, np.uint8)
    for r in range(7):
        for c in range(10):
            if (r + c) % 2 == 0:
                x0, y0 = 60 + shift + 20 * c, 50 + 20 * r
                img[y0 : y0 + 20, x0 : x0 + 20] = 0
    return img


@pytest.fixture(scope="module")
def flat_boards(tmp_path_factory):
    folder = tmp_path_factory.mktemp("boards")
    paths = []
    for k in range(3):
        paths.append(folder / f"b{k}.png")
        cv2.imwrite(str(paths[-1]), _board(6 * k))
    return paths


def test_calibrate_refuses_boards_that_leave_the_focal_length_open(capsys, tmp_path, flat_boards):
    # boards all facing the camera: OpenCV returned fx = 6.5e9 px for a 320 px image, written
    out = tmp_path / "c.json"
    argv = ["calibrate", *flat_boards, "--board", "9x6", "--square", "0.02", "--out", out]
    _refusal(capsys, argv, "focal length is undetermined", "tilted")
    assert not out.exists()


@pytest.mark.parametrize(
    "image, words",
    [
        (b"", "is not an image"),  # cv2.error: !buf.empty() in imdecode
        ("one pixel", "too small to hold a chessboard"),  # cv2.error in adaptiveThreshold
    ],
)
def test_calibrate_refuses_empty_and_tiny_images(capsys, tmp_path, image, words):
    path = tmp_path / "img.png"
    if isinstance(image, bytes):
        path.write_bytes(image)
    else:
        cv2.imwrite(str(path), np.zeros((1, 1), np.uint8))
    out = tmp_path / "c.json"
    argv = ["calibrate", path, "--board", "9x6", "--square", "0.02", "--out", out]
    _refusal(capsys, argv, words)
    assert not out.exists()


@pytest.mark.parametrize(
    "board, square, words",
    [
        ("2x2", "0.02", "3 to 100 inner corners"),  # cv2.error in findChessboardCorners
        ("99999x99999", "0.02", "3 to 100 inner corners"),  # MemoryError: 112 GiB
        ("9x6", "1e300", "0.0001 to 10"),  # cv2.error after a float32 overflow
    ],
)
def test_calibrate_refuses_boards_opencv_cannot_take(
    capsys, tmp_path, flat_boards, board, square, words
):
    out = tmp_path / "c.json"
    argv = ["calibrate", *flat_boards, "--board", board, "--square", square, "--out", out]
    _refusal(capsys, argv, words)
    assert not out.exists()


def test_calibrate_images_checks_its_board_argument(flat_boards):
    from swingspring_mj.video import calibrate_images

    with pytest.raises(ss.InputError, match="3 to 100") as err:
        calibrate_images(flat_boards, (9, 1.5), 0.02)
    assert err.value.parameter == "board"


# ------------------------------------------------------- 4. the Python API: the wrong types
@pytest.mark.parametrize(
    "option, value",
    [
        ("window_periods", math.nan),  # ValueError from np.arange
        ("window_periods", 1e300),  # "Maximum allowed size exceeded"
        ("window_periods", -2.0),  # silently raised to the smallest window
        ("window_periods", "2"),  # TypeError from a comparison
        ("plateau_fraction", math.nan),  # "cannot convert float NaN to integer"
        ("plateau_fraction", np.bool_(True)),
        ("min_prominence", 1.5),  # no maximum found, reported as a record too short
    ],
)
def test_measure_arrays_options_are_checked_by_name(option, value):
    from swingspring_mj.measure._tracked import measure_arrays

    t = np.arange(0.0, 10.0, 0.05)
    with pytest.raises(ss.InputError, match=option) as err:
        measure_arrays(t, np.cos(t), np.sin(t), **{option: value})
    assert err.value.parameter == option


@pytest.mark.parametrize(
    "call, name",
    [
        (lambda: ss.measure_file(None), "path"),
        (lambda: ss.read_any(7), "path"),
        (lambda: ss.read_trajectory(3), "path"),
        (lambda: ss.write_model(3), "out"),
    ],
)
def test_a_path_that_is_not_a_path_is_refused(call, name):
    # TypeError from pathlib: "expected str, bytes or os.PathLike object, not NoneType"
    with pytest.raises(ss.InputError, match="is not a file name") as err:
        call()
    assert err.value.parameter in (name, None)


_POS, _VEL = [0.01, 0.0, 0.005], [0.0, 0.02, 0.0]


@pytest.mark.parametrize(
    "call, name",
    [
        (lambda: ss.build_model("paper"), "params"),
        (lambda: ss.build_spec({"m": 1.0}), "params"),
        (lambda: ss.model_spec(3), "params"),
        (lambda: ss.small_oscillations(None), "params"),
        (lambda: ss.full_energy(_POS, _VEL, "paper"), "params"),
        (lambda: ss.angular_momentum(_POS, _VEL, {"m": 1.0}), "params"),
        (lambda: ss.paper_to_qpos_qvel(_POS, _VEL, None), "params"),
        (lambda: ss.qpos_qvel_to_paper([1, 0, 0, 0, 0], [0] * 4, "paper"), "params"),
        (lambda: ss.params_from_model("model.xml"), "model"),
        (lambda: ss.full_energy("abc", _VEL, ss.PAPER_PARAMS), "pos"),
        (lambda: ss.full_energy([0.0, 0.0], [0.0, 0.0], ss.PAPER_PARAMS), "pos"),
        (lambda: ss.qpos_qvel_to_paper([0, 0], [0, 0], ss.PAPER_PARAMS), "qpos"),
        (lambda: ss.trajectory_from_arrays([0, 1, 2], [0, 1], [0, 1, 2]), "x"),
        (lambda: ss.trajectory_from_arrays(np.array(1.0), 1.0, 1.0), "t"),
        (lambda: ss.trajectory_from_arrays("abc", [0], [0]), "t"),
        (lambda: ss.InitialState((10**400, 0, 0), (0, 0, 0)), "state"),
        (lambda: ss.InitialState((True, 0, 0), (0, 0, 0)), "state"),
        (lambda: ss.InitialState.from_array([True] * 6), "state"),
        (lambda: ss.read_tabular("t.csv", columns=[1.5, 2, 3]), "columns"),
        (
            lambda: ss.check_run("exact", ss.PAPER_STATE, ss.PAPER_PARAMS, duration=1, nstates=0),
            "nstates",
        ),
    ],
)
def test_the_api_names_the_argument_of_the_wrong_type(call, name):
    # each was an AttributeError, a numpy error, an OverflowError or a bool taken as 1
    with pytest.raises(ss.InputError) as err:
        call()
    assert err.value.parameter == name, (err.value.parameter, str(err.value))


def test_columns_by_number_as_ints_read_as_the_string(tmp_path):
    path = tmp_path / "t.csv"
    t = np.arange(40) * 0.1
    path.write_text("t,x,y\n" + "".join(f"{a:.1f},{np.cos(a):.4f},0\n" for a in t))
    by_string = ss.read_tabular(path, columns="1,2,3")
    by_ints = ss.read_tabular(path, columns=[1, 2, np.int64(3)])  # was AttributeError
    assert np.array_equal(by_string.pos, by_ints.pos, equal_nan=True)
    assert np.array_equal(by_string.t, by_ints.t)


# ------------------------------------------------- 5. the big-table reader (clean: a guard)
@pytest.mark.parametrize(
    "edit",
    [
        lambda r: [*r[:-1], r[-1] + "x"],  # a stray letter in the last cell
        lambda r: [*r[:30], r[30].rsplit(",", 1)[0] + ",1e400", *r[31:]],  # inf
        lambda r: [*r[:30], r[30].rsplit(",", 1)[0] + ",1e-99999999", *r[31:]],  # 0.0
        lambda r: ["5.0," + c.split(",", 1)[1] for c in r],  # one time for all rows
        lambda r: [*r[:30], ",,", *r[31:]],  # a row of delimiters
    ],
)
@pytest.mark.parametrize("newline, final", [("\n", True), ("\r\n", False)])
def test_pandas_reader_agrees_on_odd_tables(tmp_path, monkeypatch, edit, newline, final):
    rows = [f"{0.02 * i:.4f},{np.cos(0.1 * i):.5f},{np.sin(0.1 * i):.5f}" for i in range(80)]
    path = tmp_path / "t.csv"
    path.write_bytes(("t,x,y" + newline + newline.join(edit(rows)) + newline * final).encode())
    got = []
    for threshold in (0, 1 << 62):
        monkeypatch.setattr(_tabular, "PANDAS_MIN_BYTES", threshold)
        try:
            got.append(ss.read_any(path))
        except ss.SwingSpringError as exc:
            got.append(str(exc))
    a, b = got
    if isinstance(a, str) or isinstance(b, str):
        assert a == b
    else:
        assert np.array_equal(a.t, b.t) and np.array_equal(a.pos, b.pos, equal_nan=True)
        assert a.settings == b.settings


# ------------------------------------------------------------------------------ 6. monodromy
@pytest.mark.parametrize(
    "flags, words",
    [
        # every point refused its step: exit 0 and a figure of 48 failed points
        (["--dt", "0"], "dt = 0.0 s is not allowed"),
        (["--dt", "1e300"], "too coarse"),
        (["--engine", "closed-form", "--dt", "0.001"], "takes no time step"),
        # 0 was all cores, -1 one, without a word
        (["--workers", "0"], "whole number of processes >= 1"),
    ],
)
def test_monodromy_refuses_a_step_or_pool_no_point_can_take(capsys, tmp_path, flags, words):
    out = tmp_path / "m.png"
    _refusal(capsys, ["monodromy", "--out", out, *flags], words, f"(set with {flags[-2]})")
    assert not out.exists() and not (tmp_path / "m.png.runs").exists()


# ---------------------------------------------------------------------------------- 7. sweep
def test_a_sweep_file_with_a_byte_order_mark_reads(capsys, tmp_path):
    # was "not a valid TOML file: Invalid statement (at line 1, column 1)"
    pytest.importorskip("xarray")
    text = '[sweep]\nengines = ["exact"]\n[axes]\ntuning = [1.0, 1.01]\n'
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    plain, marked = tmp_path / "a" / "s.toml", tmp_path / "b" / "s.toml"
    plain.write_text(text, encoding="utf-8")
    marked.write_text(text, encoding="utf-8-sig")
    outs = []
    for path in (plain, marked):
        assert main(["sweep", str(path), "--check"]) == 0
        outs.append(capsys.readouterr().out.replace(str(path), "FILE"))
    assert outs[0] == outs[1] and "2 points" in outs[0]


# ------------------------------------------------------------------------------------ 8. fit
@pytest.fixture(scope="module")
def clip_csv(tmp_path_factory):
    tr = ss.simulate("exact", duration=440.0, sample_dt=0.05)
    path = tmp_path_factory.mktemp("fit") / "clip.csv"
    rows = np.column_stack([tr.t, tr.pos])
    path.write_text("t,x,y,z\n" + "".join(",".join(f"{v:.9g}" for v in r) + "\n" for r in rows))
    return path


@pytest.mark.parametrize(
    "held, words",
    [
        # overflowed into "length l = np.float64(nan) m ... (set with --length)", a flag fit lacks
        ("bounce_frequency=1e-300", "1e-300 times the clip's own"),
        # rad/s given as Hz
        ("swing_frequency=3.13", "6.28 times the clip's own"),
        # "l0 = l - m g / k ... is not positive ... (set with --stiffness)"
        ("swing_frequency=1.2", "at or below the swing"),
    ],
)
def test_fit_refuses_held_frequencies_no_spring_has(capsys, clip_csv, held, words):
    pytest.importorskip("mujoco.sysid")
    err = _refusal(capsys, ["fit", clip_csv, "--fixed", held], words, "(set with --fixed)")
    assert "--length" not in err and "--stiffness" not in err


# --------------------------------------------------------------------------------- 9. movies
@pytest.mark.parametrize("speed", ["1e-300", "1e-6"])
def test_a_forced_movie_still_has_a_ceiling(capsys, tmp_path, speed):
    # 1e-300 with --force: numpy's "Maximum allowed size exceeded" traceback; 1e-6: 4e7 frames
    # rendered for days (and without --force a 300-digit frame count)
    out = tmp_path / "m.gif"
    argv = ["swing-plane", "--engine", "exact", "--duration", "2", "--out", out]
    _refusal(capsys, [*argv, "--speed", speed, "--force"], "even with force", "(set with --speed)")
    assert not out.exists()
