"""What a wheel carries for the README: the example sweeps found by name (``sweep --example``,
``--list-examples``, ``--show-example``, ``--duration``), the tracked sample (``measure
--sample``, ``--write-sample``), the MJCF path (``info --model-path``), and the extraction of
the README's "Using it" block that ``.ci/wheel_check`` runs."""

from __future__ import annotations

import importlib.util
import json
import shlex
import sys
from pathlib import Path

import pytest

from swingspring_mj.cli import build_parser, main

REPO = Path(__file__).resolve().parents[1]
SWEEPS = REPO / "sweeps"
SAMPLE = REPO / "analysis" / "data" / "tracked_sample.csv"
EXAMPLES = sorted(p.stem for p in SWEEPS.glob("*.toml"))


def run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def one_line_error(err: str) -> str:
    """The single ``swingspring: error:`` line of ``err`` (no traceback)."""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("swingspring: error: "), err
    return lines[0]


def _using_it():
    spec = importlib.util.spec_from_file_location("using_it", REPO / ".ci" / "using_it.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules["using_it"] = module
    spec.loader.exec_module(module)
    return module


using_it = _using_it()


# ------------------------------------------------------------------------------ sweep examples
def test_the_examples_are_the_repository_files():
    from swingspring_mj.sweeps import example_names, example_path, readme_path

    assert EXAMPLES and example_names() == tuple(EXAMPLES)
    for name in EXAMPLES:
        assert example_path(name).read_bytes() == (SWEEPS / f"{name}.toml").read_bytes()
    assert readme_path().read_bytes() == (SWEEPS / "README.md").read_bytes()


def test_list_examples_one_line_each_with_its_description(capsys):
    import tomllib

    code, out, err = run(capsys, "sweep", "--list-examples")
    assert code == 0 and err == ""
    listed = [line for line in out.splitlines() if line and line.split()[0] in EXAMPLES]
    assert [line.split()[0] for line in listed] == EXAMPLES
    for line in listed:
        name = line.split()[0]
        description = tomllib.loads((SWEEPS / f"{name}.toml").read_text())["sweep"]["description"]
        assert line.split(None, 1)[1] == description
    assert "--example NAME" in out and "README.md" in out


def test_show_example_prints_the_file(capsys):
    code, out, _ = run(capsys, "sweep", "--show-example", "amplitude")
    assert code == 0 and out == (SWEEPS / "amplitude.toml").read_text()


def test_example_runs_the_shipped_file(capsys):
    code, out, _ = run(capsys, "sweep", "--example", "amplitude", "--check")
    assert code == 0
    assert "sweep 'amplitude' from " in out and "amplitude.toml: valid" in out
    assert "9 points" in out and "27 runs" in out


@pytest.mark.parametrize("flag", ["--example", "--show-example"])
def test_unknown_example_names_the_known_ones(capsys, flag):
    argv = ["sweep", flag, "amplitud"] + (["--check"] if flag == "--example" else [])
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    line = one_line_error(err)
    assert "'amplitud'" in line and ", ".join(EXAMPLES) in line


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["sweep", "x.toml", "--example", "tuning", "--check"], "not both"),
        (["sweep", "--check"], "--example NAME"),
        (["sweep", "--list-examples", "--example", "tuning"], "--example"),
        (["sweep", "--show-example", "tuning", "x.toml"], "SWEEP.toml"),
        (["sweep", "--list-examples", "--show-example", "tuning"], "--show-example"),
    ],
)
def test_example_flags_refuse_a_second_source(capsys, argv, words):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    assert words in one_line_error(err)


def test_duration_replaces_the_base_duration(capsys):
    from swingspring_mj.analysis.sweep import load_sweep
    from swingspring_mj.sweeps import example_path

    full = load_sweep(example_path("amplitude"))
    short = load_sweep(example_path("amplitude"), duration=20.0)
    # duration_scaling = "inverse-scale" still applies: each point runs 20 s / scale
    assert [p["duration"] for p in short.points] == pytest.approx(
        [p["duration"] / 50.0 for p in full.points]
    )
    assert short.spec_hash != full.spec_hash  # a shortened sweep never resumes the full one
    code, out, _ = run(capsys, "sweep", "--example", "tuning", "--duration", "50", "--check")
    assert code == 0 and "450 simulated s per engine" in out


@pytest.mark.parametrize("value", ["0", "-5", "inf", "nan"])
def test_duration_must_be_positive_and_finite(capsys, value):
    code, _, err = run(capsys, "sweep", "--example", "tuning", "--duration", value, "--check")
    assert code == 2
    line = one_line_error(err)
    assert "positive and finite" in line and "--duration" in line


def test_duration_refused_for_a_swept_duration(tmp_path, capsys):
    f = tmp_path / "d.toml"
    f.write_text('[sweep]\nengines = ["modulation"]\n[axes]\nduration = [500.0, 1000.0]\n')
    code, _, err = run(capsys, "sweep", str(f), "--duration", "100", "--check")
    assert code == 2 and "swept in [axes]" in one_line_error(err)


def test_a_shortened_example_runs(tmp_path, capsys):
    pytest.importorskip("xarray")
    import xarray as xr

    out = tmp_path / "t.nc"
    code, _, err = run(
        capsys, "sweep", "--example", "tuning", "--duration", "5", "--workers", "1",
        "--quiet", "--out", str(out),
    )  # fmt: skip
    # 5 s is too short to measure any point: every run is made and recorded, none measured,
    # so the sweep gave no result and says so (exit 1), with the files written
    assert code == 1 and "none of the 18 runs gave a result" in err
    ds = xr.load_dataset(out)
    assert set(ds.duration_s.values.ravel()) == {5.0}
    status = [str(s) for s in ds.status.values.ravel()]
    assert status and all(s.startswith("measurement failed") for s in status), status[:3]


# --------------------------------------------------------------------------- the tracked sample
def test_measure_sample_is_the_shipped_file_in_mm(capsys):
    code, out, _ = run(capsys, "measure", "--sample", "--json")
    assert code == 0
    code, direct, _ = run(capsys, "measure", str(SAMPLE), "--units", "mm", "--json")
    assert code == 0
    assert json.loads(out) == json.loads(direct)


def test_write_sample_copies_it_and_keeps_an_existing_file(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, _ = run(capsys, "measure", "--write-sample", "clip.csv")
    assert code == 0 and "wrote clip.csv" in out and "--units mm" in out
    assert (tmp_path / "clip.csv").read_bytes() == SAMPLE.read_bytes()
    (tmp_path / "clip.csv").write_text("mine")
    code, _, err = run(capsys, "measure", "--write-sample", "clip.csv")
    assert code == 2 and "already exists" in one_line_error(err)
    assert (tmp_path / "clip.csv").read_text() == "mine"
    assert run(capsys, "measure", "--write-sample", "clip.csv", "--force")[0] == 0
    assert (tmp_path / "clip.csv").read_bytes() == SAMPLE.read_bytes()
    assert [p.name for p in tmp_path.iterdir()] == ["clip.csv"]  # no temporary left


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["measure", "--write-sample", "clip.npz"], ".csv"),
        (["measure", "run.npz", "--write-sample", "clip.csv"], "without 'run.npz'"),
        (["measure", "--sample", "--write-sample", "clip.csv"], "without --sample"),
        (["measure", "run.npz", "--sample"], "not both"),
        (["measure", "--sample", "--units", "m"], "leave out --columns, --units"),
        (["measure"], "--sample"),
    ],
)
def test_sample_flags_refuse_bad_combinations(tmp_path, capsys, monkeypatch, argv, words):
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    assert words in one_line_error(err)
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------------------ the model path
@pytest.mark.parametrize(
    ("which", "name"), [(None, "scene.xml"), ("spring", "swinging_spring.xml")]
)
def test_model_path_prints_a_loadable_mjcf(capsys, which, name):
    import mujoco

    code, out, _ = run(capsys, "info", "--model-path", *([which] if which else []))
    assert code == 0
    path = Path(out.strip())
    assert out.count("\n") == 1 and path.name == name
    assert path.read_bytes() == (REPO / "models" / name).read_bytes()
    assert mujoco.MjModel.from_xml_path(str(path)).nbody >= 2


def test_model_path_refuses_real_spring_options(capsys):
    code, out, err = run(capsys, "info", "--model-path", "--spring-mass", "0.1")
    assert code == 2 and out == "" and "point mass" in one_line_error(err)


# --------------------------------------------------------------------- the "Using it" extraction
DOC = """# x

## Using it

```
swingspring info                         # a comment
swingspring simulate --duration 1000 --out run.npz   # long
swingspring precession --duration 300
swingspring render --duration 1000 --speed 40 --out s.mp4
swingspring sweep --example amplitude --out amp.nc   # slow
swingspring sweep --list-examples
echo "a # b" 'c#d' e#f # gone
python -m mujoco.viewer --mjcf "$(swingspring info --model-path)"   # a display
```

```
not this block
```

## Next
"""


def test_using_it_block_lines_and_rules():
    raw = using_it.block_lines(DOC, "## Using it")
    assert len(raw) == 8 and raw[0].endswith("# a comment")
    lines = [using_it.as_checked(using_it.strip_comment(line)) for line in raw]
    assert lines == [
        "swingspring info",
        "swingspring simulate --duration 500 --out run.npz",
        "swingspring precession --duration 300",
        "swingspring render --duration 100 --speed 40 --out s.mp4",
        "swingspring sweep --example amplitude --out amp.nc --duration 500",
        "swingspring sweep --list-examples",
        "echo \"a # b\" 'c#d' e#f",
        'python -c "import sys, mujoco; mujoco.MjModel.from_xml_path(sys.argv[1])" '
        '"$(swingspring info --model-path)"',
    ]


def test_using_it_refuses_a_missing_block(tmp_path, capsys):
    f = tmp_path / "doc.md"
    f.write_text("## Using it\n\nno block here\n\n## Other\n\n```\nx\n```\n")
    assert using_it.main([str(f)]) == 1
    assert "no complete ``` block" in capsys.readouterr().err
    assert using_it.main([str(f), "--marker", "## Missing"]) == 1
    assert "no heading" in capsys.readouterr().err


def test_readme_using_it_lines_parse():
    """Every ``swingspring`` line of the README's block is a valid command line as written
    (``.ci/wheel_check`` runs them from a wheel; this catches a misspelt flag in seconds)."""
    raw = using_it.block_lines((REPO / "README.md").read_text(), "## Using it")
    lines = [line for line in map(using_it.strip_comment, raw) if line]
    assert lines
    for line in lines:
        words = shlex.split(line)
        if words[0] != "swingspring":
            assert using_it.VIEWER.match(line), (
                f"only the viewer line may run another program: {line}"
            )
            continue
        parser = build_parser(words[1])
        try:
            parser.parse_args(words[1:])
        except SystemExit as exc:
            pytest.fail(f"README's Using it line does not parse ({exc.code}): {line}")
