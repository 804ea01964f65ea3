"""`qauv run --animate`: the GIF's frames and timing, and the vehicle's geometry it draws."""
import math

import numpy as np
import pytest
from PIL import Image

from qauv.cli import main
from qauv.plant.thrusters import allocation_matrix
from qauv.studies.figures.animation import CAPTION, LEGEND, SIZE, body_points, frame_times


def test_frame_times():
    assert np.allclose(frame_times(0.0, 600.0, 20.0, 10.0), np.arange(301) * 2.0)
    assert np.allclose(frame_times(1.0, 2.05, 1.0, 4.0), [1.0, 1.25, 1.5, 1.75, 2.0])


def test_body_points_give_the_allocations_moments():
    """The thrusters' positions and directions drawn are those of the allocation matrix: r_i x d_i is column i's
    moment (level vehicle, so that body and NED axes coincide), |d_i| = 1, and the hand point lies delta ahead."""
    x0, y0, alpha = 0.4, 0.2, math.pi / 6
    arms, directions, hand = body_points(0.0, 0.0, 0.0, x0, y0, alpha, 0.1)
    B = np.array(allocation_matrix(alpha, x0, y0))
    assert np.allclose(directions, B[:3].T) and np.allclose(np.cross(arms, directions), B[3:].T)
    assert np.allclose(np.linalg.norm(directions, axis=1), 1.0)
    _, _, hand = body_points(0.0, 0.0, math.pi / 2, x0, y0, alpha, 0.1)
    assert np.allclose(hand, (0.0, 0.1, 0.0)), "heading east: the hand point 0.1 m east"


def test_animate_writes_one_frame_per_speed_over_fps(workdir, capsys):
    assert main(["run", "--stop-time", "2", "--animate", "--animate-speed", "0.5", "--animate-fps", "2",
                 "--out", "out"]) == 0
    assert "wrote out/animation.gif" in capsys.readouterr().out
    with Image.open(workdir / "out" / "animation.gif") as gif:
        assert gif.n_frames == 9 and gif.size == (SIZE[0], SIZE[1] + LEGEND + CAPTION)
        assert gif.info["duration"] == 500
        first = np.asarray(gif.convert("RGB"))
        gif.seek(8)
        last = np.asarray(gif.convert("RGB"))
    assert not np.array_equal(first, last), "the vehicle moves"


def test_animate_without_the_plant_is_refused(tmp_path, controller_fmu, capsys):
    path = tmp_path / "system.toml"
    path.write_text(f'stop_time = 0.1\n[components.controller]\nfmu = "{controller_fmu}"\n[output]\nanimate = true\n')
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    assert capsys.readouterr().err.strip().startswith("qauv run: --animate: the system has no instance plant")


@pytest.mark.parametrize("speed", ["0", "-2", "inf"])
def test_bad_speed(tmp_path, capsys, speed):
    assert main(["run", "--animate", "--animate-speed", speed, "--out", str(tmp_path)]) == 2
    assert capsys.readouterr().err.strip() == f"qauv run: --animate-speed {float(speed)!r}: expected a finite " \
                                              "number > 0"


def test_the_mp4_has_the_gifs_frames(workdir):
    """Where imageio-ffmpeg is installed: animation.mp4 beside the GIF, the same number of frames of the same size
    and rate, each frame (up to the video's compression) nearer its own GIF frame than any other."""
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    assert main(["run", "--stop-time", "2", "--animate", "--animate-speed", "0.5", "--animate-fps", "2",
                 "--out", "out"]) == 0
    reader = imageio_ffmpeg.read_frames(str(workdir / "out" / "animation.mp4"))
    meta = next(reader)
    width, height = meta["size"]
    video = [np.frombuffer(frame, np.uint8).reshape(height, width, 3) for frame in reader]
    with Image.open(workdir / "out" / "animation.gif") as gif:
        assert (width, height) == gif.size and meta["fps"] == 2
        pictures = []
        for k in range(gif.n_frames):
            gif.seek(k)
            pictures.append(np.asarray(gif.convert("RGB"), dtype=float))
    assert len(video) == len(pictures) == 9
    distance = np.array([[np.mean(np.abs(frame - picture)) for picture in pictures] for frame in video])
    assert np.array_equal(distance.argmin(axis=1), np.arange(9)), "each video frame nearest its own GIF frame"
