"""`fcctl animate`: a short real run animated, read back as a GIF (and an MP4 where an encoder
is), the drawn geometry checked against the log, and the command's errors as processes."""

from __future__ import annotations

import itertools
import math
import shutil
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from PIL import Image, ImageSequence
from ruamel.yaml import YAML

from fcctl.config import load_experiment
from fcctl.errors import ConfigError
from fcctl.experiment.run_dir import simulate
from fcctl.logs import read_stage
from fcctl.plots import animate as anim
from fcctl.plots.run import IncompleteRunError
from tests.bad_input.harness import TMP, Case, params, run_case
from tests.conftest import random_poses

#: The pixel size the docs promise (docs/animate.md): 8 x 4 in at 100 dpi.
SIZE = (800, 400)


@pytest.fixture(scope="module")
def short_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The paper's point-surface run, 1.5 s: the approach, the touch and the force ramp."""
    out = tmp_path_factory.mktemp("animate") / "run"
    result = simulate(load_experiment(None, ["task.duration=1.5"]), out, ["none", "4.4"])
    assert result.summary["status"] == "complete"
    return out


def log_duration(bag: Path) -> float:
    """Duration of a stage log [s] as its metadata.yaml states it (first to last message)."""
    info = YAML(typ="safe").load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    return info["duration"]["nanoseconds"] / 1e9


def gif_frames(path: Path) -> list[np.ndarray]:
    with Image.open(path) as image:
        return [np.asarray(f.convert("RGB")) for f in ImageSequence.Iterator(image)]


def test_gif_has_one_frame_per_period_of_the_stage_and_the_promised_size(
    short_run: Path, tmp_path: Path
) -> None:
    out = tmp_path / "none.gif"
    animation = anim.animate_run(short_run, out, stage="none", fps=10)
    with Image.open(out) as image:
        assert image.format == "GIF"
        assert image.size == SIZE
        assert image.n_frames == math.floor(log_duration(short_run / "none") * 10) + 1 == 15
        assert image.info["duration"] == 100  # ms per frame at 10 fps
    assert animation.frames == 15 and animation.size == SIZE and animation.stage == "none"


def test_default_stage_is_the_last_complete_one(short_run: Path, tmp_path: Path) -> None:
    assert anim.animate_run(short_run, tmp_path / "a.gif", fps=2).stage == "4.4"


def test_frames_change_where_the_robot_moves_and_only_there(
    short_run: Path, tmp_path: Path
) -> None:
    out = tmp_path / "a.gif"
    anim.animate_run(short_run, out, stage="none", fps=10)
    frames = gif_frames(out)
    record = read_stage(short_run / "none")
    config = load_experiment(short_run / "config.yaml").config
    geometry = anim.stage_geometry(record, config, fps=10, factor=100)
    moved = np.abs(geometry.tool[-1] - geometry.tool[0]).max()
    assert moved > 1e-3  # the approach: the tool moved by millimetres
    # The close-up (right half) shows the tool: it changes from the first frame to the last;
    # the figure's title row above the axes does not.
    right = (slice(60, None), slice(SIZE[0] // 2, None))
    assert np.abs(frames[-1][right].astype(int) - frames[0][right]).sum() > 0
    title = (slice(0, 12), slice(SIZE[0] // 4, 3 * SIZE[0] // 4))
    assert all(np.array_equal(f[title], frames[0][title]) for f in frames)
    # The corner text (time, δ) changes in every frame.
    corner = (slice(20, 90), slice(0, 150))
    assert all(not np.array_equal(a[corner], b[corner]) for a, b in itertools.pairwise(frames))


def test_the_real_tool_is_where_the_log_puts_the_tcp(short_run: Path) -> None:
    record = read_stage(short_run / "4.4")
    config = load_experiment(short_run / "config.yaml").config
    geometry = anim.stage_geometry(record, config, fps=20, factor=100)
    # The five screwdrivers' tips lie on the bolt circle around the logged real tcp a'.
    tips = geometry.tool[:, -5:, 1, :]
    centre = tips.mean(axis=1)
    indices = np.searchsorted(record.plant_time, geometry.times, side="right") - 1
    np.testing.assert_allclose(centre, record.tcp_pose[indices, :3], atol=1e-9)
    np.testing.assert_allclose(geometry.tcp, record.tcp_pose[indices, :3], atol=1e-12)


def test_the_true_deflection_agrees_with_the_sensor_reading(short_run: Path) -> None:
    """The deflection the animation exaggerates comes from the real tcp and the joints; the
    sensor's reading (logged separately, with noise and quantisation) must agree with it."""
    record = read_stage(short_run / "4.4")
    config = load_experiment(short_run / "config.yaml").config
    fps = 1 / config.interface.period  # one frame per controller cycle
    geometry = anim.stage_geometry(record, config, fps=fps, factor=1)
    reading = anim.pose_matrices(record.measured_deflection)
    n = min(len(reading), len(geometry.times))
    measured = np.array([anim.deflection_vector(pin.SE3(T)) for T in reading[:n]])
    assert np.abs(geometry.deflection[:n, 3:]).max() > 5e-4  # a visible tilt is there
    np.testing.assert_allclose(geometry.deflection[:n, :3], measured[:, :3], atol=1e-5)
    np.testing.assert_allclose(geometry.deflection[:n, 3:], measured[:, 3:], atol=1e-4)


@pytest.mark.parametrize("factor", [0.0, 1.0, 100.0, -30.0])
def test_exaggerated_deflection_is_factor_times_the_deflection(factor: float) -> None:
    for T in random_poses(20, seed=3):
        small = pin.SE3(pin.exp3(1e-3 * pin.log3(T.rotation)), 1e-4 * T.translation)
        p, phi = small.translation, pin.log3(small.rotation)
        exaggerated = anim.exaggerated_deflection(small, factor)
        np.testing.assert_allclose(exaggerated.translation, factor * p, atol=1e-15)
        np.testing.assert_allclose(pin.log3(exaggerated.rotation), factor * phi, atol=1e-12)
    one = anim.exaggerated_deflection(small, 1.0)
    assert one.isApprox(small, 1e-12)


def test_the_drawn_copy_is_turned_by_factor_times_the_deflection(short_run: Path) -> None:
    """The copy drawn in the animation (its segments) relative to the real tool drawn beside
    it: turned by (K - 1) φ about the same point, for the deflection φ of the frame."""
    record = read_stage(short_run / "4.4")
    config = load_experiment(short_run / "config.yaml").config
    factor = 100.0
    geometry = anim.stage_geometry(record, config, fps=10, factor=factor)
    body = anim.tool_segments(config.tool.tcp_offset).reshape(-1, 3)
    for k in range(0, len(geometry.times), 3):
        R_real, t_real = fit_pose(body, geometry.tool[k].reshape(-1, 3))
        R_copy, t_copy = fit_pose(body, geometry.exaggerated[k].reshape(-1, 3))
        phi, p = geometry.deflection[k, 3:], geometry.deflection[k, :3]
        np.testing.assert_allclose(pin.log3(R_real.T @ R_copy), (factor - 1) * phi, atol=1e-9)
        # Both hang from the sensor: its frame is the real pose without the deflection.
        R_s = R_real @ pin.exp3(phi).T
        t_s = t_real - R_s @ p
        np.testing.assert_allclose(R_copy, R_s @ pin.exp3(factor * phi), atol=1e-9)
        np.testing.assert_allclose(t_copy, t_s + R_s @ (factor * p), atol=1e-9)


def fit_pose(body: np.ndarray, world: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The rigid motion (R, t) with world = R body + t (least squares, Kabsch)."""
    cb, cw = body.mean(axis=0), world.mean(axis=0)
    u, _, vt = np.linalg.svd((world - cw).T @ (body - cb))
    R = u @ np.diag([1, 1, np.linalg.det(u @ vt)]) @ vt
    return R, cw - R @ cb


@pytest.mark.skipif(anim.ffmpeg() is None, reason="no ffmpeg on PATH nor from imageio-ffmpeg")
def test_mp4_where_an_encoder_is_available(short_run: Path, tmp_path: Path) -> None:
    out = tmp_path / "a.mp4"
    animation = anim.animate_run(short_run, out, stage="none", fps=10)
    data = out.read_bytes()
    assert data[4:8] == b"ftyp"  # an ISO media file
    assert animation.frames == 15
    try:
        import imageio_ffmpeg
    except ImportError:
        return
    frames, seconds = imageio_ffmpeg.count_frames_and_secs(str(out))
    assert frames == 15 and seconds == pytest.approx(1.5, abs=0.1)


def test_mp4_without_an_encoder_is_refused_before_any_work(
    short_run: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(anim, "ffmpeg", lambda: None)
    with pytest.raises(ConfigError, match="MP4 needs ffmpeg"):
        anim.animate_run(short_run, tmp_path / "a.mp4")
    assert not list(tmp_path.iterdir())


def test_an_incomplete_run_is_refused_unless_allowed(short_run: Path, tmp_path: Path) -> None:
    run = tmp_path / "run"
    shutil.copytree(short_run, run)
    (run / "4.4").rename(run / "4.4.failed")
    summary = (run / "summary.json").read_text().replace('"complete"', '"failed"')
    (run / "summary.json").write_text(summary)
    with pytest.raises(IncompleteRunError, match=r"stage 4\.4 failed"):
        anim.animate_run(run, tmp_path / "a.gif")
    assert not (tmp_path / "a.gif").exists()
    animation = anim.animate_run(run, tmp_path / "a.gif", fps=2, allow_incomplete=True)
    assert animation.stage == "none"  # the last complete stage
    assert any("4.4 failed" in note for note in animation.incomplete)
    failed = anim.animate_run(run, tmp_path / "b.gif", fps=2, stage="4.4", allow_incomplete=True)
    assert failed.stage == "4.4"


def copy_short_run(directory: Path) -> None:
    shutil.copytree(_SHORT_RUN["path"], directory / "run")


_SHORT_RUN: dict[str, Path] = {}

RUN = ("run/**",)  # the copied run may be left as it is
CASES = [
    Case("no-such-run", "paths", ("animate", "nope", "--out", "a.gif"), 2,
         r"^error: nope: no such run directory\n$"),
    Case("not-a-run", "paths", ("animate", ".", "--out", "a.gif"), 2,
         r"^error: \.: not a run directory: no summary.json"),
    Case("no-such-stage", "cli", ("animate", "run", "--stage", "4.2", "--out", "a.gif"), 2,
         r"^error: run: --stage: no stage '4.2' in this run \(its stage logs: none, 4.4\)\n$",
         setup=copy_short_run, leaves=RUN),
    Case("unknown-suffix", "paths", ("animate", "run", "--out", "a.png"), 2,
         r"^error: a.png: --out: unknown suffix '.png': name a .gif or .mp4 file\n$",
         setup=copy_short_run, leaves=RUN),
    Case("no-suffix", "paths", ("animate", "run", "--out", "anim"), 2,
         r"^error: anim: --out: unknown suffix '\(none\)'", setup=copy_short_run, leaves=RUN),
    Case("out-is-a-directory", "paths", ("animate", "run", "--out", "run"), 2,
         r"^error: run: --out: is a directory; name a .gif or .mp4 file\n$",
         setup=copy_short_run, leaves=RUN),
    Case("out-inside-a-file", "paths", ("animate", "run", "--out", "run/config.yaml/a.gif"), 2,
         r"^error: run/config.yaml/a.gif: --out: lies inside run/config.yaml, which is not a "
         r"directory\n$", setup=copy_short_run, leaves=RUN),
    Case("out-unwritable", "paths", ("animate", "run", "--out", "/proc/self/fcctl.gif"), 2,
         r"^error: /proc/self/fcctl.gif: --out: cannot be written", setup=copy_short_run,
         leaves=RUN),
    Case("out-name-too-long", "paths", ("animate", "run", "--out", "n" * 300 + ".gif"), 2,
         r"^error: n+\.gif: --out: the name 'n+'\.\.\. is 304 bytes long", setup=copy_short_run,
         leaves=RUN),
    Case("fps-zero", "cli", ("animate", "run", "--out", "a.gif", "--fps", "0"), 2,
         r"^error: --fps: must be in \(0, 120\], got 0\n$", setup=copy_short_run, leaves=RUN),
    Case("fps-nan", "cli", ("animate", "run", "--out", "a.gif", "--fps", "nan"), 2,
         r"^error: --fps: must be in \(0, 120\], got nan\n$", setup=copy_short_run, leaves=RUN),
    Case("exaggerate-inf", "cli", ("animate", "run", "--out", "a.gif", "--exaggerate", "inf"), 2,
         r"^error: --exaggerate: must be a finite number, got inf\n$", setup=copy_short_run,
         leaves=RUN),
    Case("incomplete-run", "logs", ("animate", "run", "--out", "a.gif"), 1,
         r"^error: run: incomplete run: stage 4.4 failed.*pass --allow-incomplete",
         setup=lambda d: (copy_short_run(d), (d / "run/4.4").rename(d / "run/4.4.failed")),
         leaves=RUN),
    Case("written", "paths", ("animate", "run", "--out", "new/dir/a.gif", "--fps", "4"), 0,
         r"^$", stdout=r"^wrote new/dir/a.gif \(stage 4.4, 6 frames, 800 x 400\)\n$",
         setup=copy_short_run, leaves=(*RUN, "new/dir/a.gif")),
]  # fmt: skip


@pytest.mark.parametrize("case", params(CASES))
def test_case(case: Case, short_run: Path, tmp_path: Path) -> None:
    _SHORT_RUN["path"] = short_run
    assert TMP not in " ".join(case.argv)
    run_case(case, tmp_path)
