"""The Python package against the command line and the built-in followers: a follower written
here must reproduce the built-in one to the digit, the traces, metrics and frames must be the
CLI's, and bad input must raise the exceptions the package promises."""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import pathreel

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python" / "examples"))

from heading_follower import HeadingFollower  # noqa: E402


def pathreel_cli():
    """The pathreel binary: PATHREEL_BIN, or the release build in target/."""
    binary = Path(os.environ.get("PATHREEL_BIN", ROOT / "target" / "release" / "pathreel"))
    if not binary.exists():
        pytest.fail(f"no pathreel binary at {binary}: run `cargo build --release` (or set PATHREEL_BIN)")
    return binary


def cli(*args, cwd=ROOT):
    done = subprocess.run([str(pathreel_cli()), *args], cwd=cwd, capture_output=True, text=True,
                          env={**os.environ, "NODEVICE_SELECT": "1"})
    assert done.returncode == 0, done.stderr
    return done.stdout


@pytest.mark.parametrize("robot", ["ideal", "husky"])
def test_a_python_heading_follower_reproduces_the_built_in_one_to_the_digit(robot):
    scenario = pathreel.Scenario.article()
    built_in = scenario.run(robot=robot, mode="closed")
    python = scenario.run(robot=robot, mode="closed", controller=HeadingFollower(scenario))
    assert python.label == f"{robot} python"
    for column, values in built_in.trace.items():
        assert np.array_equal(values, python.trace[column]), column
    # The same numbers; only the follower's name says which drove.
    ours, theirs = python.metrics, built_in.metrics
    assert (ours.pop("follower"), theirs.pop("follower")) == ("python", "heading")
    assert ours == theirs
    assert ours["reached"]


def test_traces_and_metrics_equal_the_clis(tmp_path):
    csv = tmp_path / "husky.csv"
    printed = json.loads(cli("run", "--robot", "husky", "--mode", "closed", "--json", "--trace", str(csv)))
    run = pathreel.Scenario.article().run(robot="husky", mode="closed")
    assert run.metrics == printed
    assert run.to_csv() == csv.read_text()
    columns = np.genfromtxt(csv, delimiter=",", names=True)
    for ours, theirs in [("t", "t_s"), ("x", "x_m"), ("y", "y_m"), ("yaw", "yaw_rad"), ("v_left", "v_left")]:
        assert np.array_equal(run.trace[ours], columns[theirs]), ours


def test_a_frame_equals_the_clis_png_byte_for_byte(tmp_path):
    out = tmp_path / "frame.png"
    cli("frame", "--time", "25", "--width", "480", "--height", "160", "--out", str(out))
    runs = pathreel.Scenario.article().runs()
    frame = pathreel.Comparison(runs, width=480, height=160).frame(25)
    assert frame.shape == (160, 480, 4) and frame.dtype == np.uint8
    assert frame.png() == out.read_bytes()
    assert frame._repr_png_()[:8] == b"\x89PNG\r\n\x1a\n"
    result = pathreel.compare(out, np.asarray(frame))
    assert result.matches and result.differing_pixels == 0
    assert result.diff.shape == (160, 480, 3)


def test_plan_and_scenario_chain():
    scenario = pathreel.Scenario.article()
    plan = scenario.plan()
    assert (plan.cells, plan.expanded, round(plan.cost, 2)) == (25, 142, 28.14)
    assert plan.waypoints.shape == (8, 2) and plan.waypoints.dtype == np.float64
    changed = pathreel.Scenario.article().set("control.k_omega", 5).set("control.follower", "stanley")
    assert 'k_omega = 5' in changed.to_toml() and 'follower = "stanley"' in changed.to_toml()
    pure = scenario.run(robot="ideal", set={"control.follower": "pure_pursuit"})
    assert pure.metrics["reached"]


def test_the_tread_is_the_robots_own_unless_the_scenario_sets_it():
    assert pathreel.Scenario.article().tread_m == 0.555
    caster = ROOT / "tests" / "fixtures" / "robots" / "caster_bot" / "caster_bot.urdf"
    own = pathreel.Scenario.article().set("robot.urdf", str(caster))
    assert abs(own.tread_m - 0.16) < 1e-6
    assert "tread_m" not in own.to_toml()
    assert own.set("control.tread_m", 0.2).tread_m == 0.2
    assert pathreel.Scenario.article().footprint_m == (1.0, 0.69)
    length, width = own.footprint_m
    assert abs(length - 0.204) < 1e-5 and abs(width - 0.178) < 1e-4
    # A table key takes a dict.
    args = pathreel.Scenario.article().set("robot.xacro_args", {"gazebo_controllers": "none", "x": "1"})
    assert '[robot.xacro_args]\ngazebo_controllers = "none"\nx = "1"\n' in args.to_toml()
    with pytest.raises(ValueError, match="nosuch.urdf"):
        pathreel.Scenario.article().set("robot.urdf", str(ROOT / "nosuch.urdf")).tread_m


def test_bad_keys_and_values_raise_value_error():
    scenario = pathreel.Scenario.article()
    with pytest.raises(ValueError, match="unknown field `nosuch`"):
        scenario.set("control.nosuch", 1.0)
    with pytest.raises(ValueError, match="must be in"):
        scenario.set("control.k_omega", -1.0)
    with pytest.raises(ValueError, match="not a key"):
        scenario.set("nodot", 1)
    with pytest.raises(ValueError, match="robot \"tank\""):
        scenario.run(robot="tank")
    with pytest.raises(ValueError, match="mode \"fast\""):
        scenario.run(mode="fast")
    with pytest.raises(ValueError, match="closed-loop"):
        scenario.run(mode="open", controller=lambda t, pose, plan: (0.1, 0.1))
    with pytest.raises(ValueError, match="no such file|cannot be read|scenario"):
        pathreel.Scenario.load("/nonexistent/scenario.toml")
    with pytest.raises(TypeError):
        scenario.set("control.k_omega", object())


def test_a_raising_controller_surfaces_its_traceback_and_the_run():
    def controller(t, pose, plan):
        if t >= 1.0:
            raise ZeroDivisionError("the controller's own bug")
        return 0.5, 0.5

    with pytest.raises(ZeroDivisionError, match="the controller's own bug") as caught:
        pathreel.Scenario.article().run(robot="ideal", controller=controller, label="mine")
    frames = [entry.name for entry in caught.traceback]
    assert "controller" in frames, frames
    if sys.version_info >= (3, 11):
        assert any("run `mine` at t = 1.00 s" in note for note in caught.value.__notes__)
    with pytest.raises(TypeError, match="returns \\(v_left, v_right\\)"):
        pathreel.Scenario.article().run(robot="ideal", controller=lambda t, pose, plan: "fast")


def test_python_runs_are_records_like_any_other(tmp_path):
    scenario = pathreel.Scenario.article()
    stop_at = {"t": 0}

    def straight(t, pose, plan):
        stop_at["t"] = t
        return None if t >= 5.0 else (0.8, 0.8)

    runs = [
        scenario.run(robot="husky", mode="open"),
        scenario.run(robot="husky", mode="closed"),
        scenario.run(robot="ideal", controller=straight, label="straight"),
    ]
    assert abs(stop_at["t"] - 5.0) < 1e-9
    assert abs(runs[2].metrics["time_s"] - 5.05) < 1e-9, "the stop tick still holds its command"
    assert runs[2].metrics["believed_reached"] and not runs[2].metrics["reached"], "done, not there"
    comparison = pathreel.Comparison(runs, width=480, height=320)
    assert comparison.size == (480, 320)
    clip = comparison.render(tmp_path / "clip", fps=2, speed=20, mp4="off", frames=False)
    assert clip["gif"] and Path(clip["gif"]).exists() and clip["frames"] > 0
    assert "<img" in clip._repr_html_()


def test_replay_is_the_clis_page_and_shows_itself_in_a_notebook(tmp_path):
    page = tmp_path / "replay.html"
    cli("replay", "--out", str(page))
    replay = pathreel.replay(pathreel.Scenario.article())
    assert replay.html == page.read_text(encoding="utf-8")
    shown = replay._repr_html_()
    assert shown.startswith("<iframe") and "srcdoc=" in shown and "<script" not in shown
    one = pathreel.replay([pathreel.Scenario.article().run(robot="ideal", mode="closed")], fps=10)
    assert '"keys":' in one.html and '"fps":10.0' in one.html
    saved = tmp_path / "one.html"
    one.save(saved)
    assert saved.read_text(encoding="utf-8") == one.html
    with pytest.raises(ValueError, match="replay.max_mb"):
        pathreel.replay(pathreel.Scenario.article(), max_mb=0.1)
