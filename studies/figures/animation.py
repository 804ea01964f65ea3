"""`qauv run --animate`: a 3-D animation of the vehicle, DIR/animation.gif (and .mp4 where imageio-ffmpeg is).

The view follows the vehicle in ROS's ENU frame (qauv.studies.ros2.frames; up
is up), a cube of 2 HALF_WIDTH around it with no tick labels (they would
cost three quarters of the drawing; the frame's caption gives the time and
the position): the X-shaped thruster arms, the hand-position point at delta ahead
of it along its body x axis (docs/controllers.md), the reference trajectory,
the vehicle's trail, and the four thrust arrows along the thrusters' axes, of
length proportional to the applied thrust and coloured by |F| / F_max (green
at no thrust, red at saturation, as the recording's markers). Frames are
drawn by matplotlib (Agg) and written by Pillow's GIF writer with one palette
for the whole film; no external program is needed.
The MP4 is written through imageio-ffmpeg's own ffmpeg binary when that
package is importable, else skipped.
"""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib
import numpy as np
from PIL import Image, ImageDraw, ImageFont

from qauv.cosim.engine.results import MissingColumn
from qauv.plant.kinematics import J1
from qauv.plant.thrusters import LAYOUT
from qauv.studies.figures.animation_options import FPS, SPEED, check_rate
from qauv.studies.ros2.frames import enu_vector
from qauv.studies.ros2.topics import saturation

matplotlib.use("Agg")  # before pyplot: the frames are drawn off screen (this module is imported only to animate)
import matplotlib.pyplot as plt  # noqa: E402

if TYPE_CHECKING:
    from collections.abc import Generator, Mapping

    from matplotlib.figure import Figure
    from numpy.typing import NDArray
    from PIL.Image import Image as PILImage
    from PIL.ImageFont import FreeTypeFont

    from qauv.cosim.engine.results import Result

#: Frame size (pixels) at the default settings: the 3-D view; a legend strip above it, a caption below.
SIZE = (480, 360)
LEGEND, CAPTION = 36, 12  # pixels; 360 + 48 = 408, a multiple of the MP4 macro block (8)
#: Half-width (m) of the cube the view keeps around the vehicle.
HALF_WIDTH = 1.5
#: The trail's length (s) behind the vehicle.
TRAIL = 60.0
#: Length (m) of a thrust arrow at |F| = F_max.
ARROW = 0.8
#: The plant's columns the animation needs.
POSE = tuple(f"plant.{n}" for n in ("x", "y", "z", "phi", "theta", "psi"))
THRUSTS = tuple(f"plant.F{i}_applied" for i in (1, 2, 3, 4))
REFERENCE = ("controller.x_ref", "controller.y_ref", "controller.z_ref")


def frame_times(t0: float, t1: float, speed: float, fps: float) -> NDArray[np.floating]:
    """The simulated times (s) of the frames: every speed / fps seconds from t0 to t1 (both included when t1 falls
    on one)."""
    dt = speed / fps
    return t0 + dt * np.arange(int(np.floor((t1 - t0) / dt + 1e-9)) + 1)


def body_points(phi: float, theta: float, psi: float, x0: float, y0: float, alpha: float,
                delta: float) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The vehicle's points in NED body axes turned into NED (m): arm ends (4, 3), thrust directions (4, 3), hand
    point (3,). Thruster i sits at (a_i x0, b_i y0, 0) and pushes along (cos alpha, 0, a_i b_i sin alpha) (FRD)."""
    R = np.array(J1(phi, theta, psi))
    arms = np.array([(a * x0, b * y0, 0.0) for a, b in LAYOUT]) @ R.T
    directions = np.array([(np.cos(alpha), 0.0, a * b * np.sin(alpha)) for a, b in LAYOUT]) @ R.T
    return arms, directions, R @ np.array([delta, 0.0, 0.0])


def animate(result: Result, out: Path, vehicle: Mapping[str, float], speed: float = SPEED, fps: float = FPS,
            size: tuple[int, int] = SIZE, mp4: bool = True) -> list[Path]:
    """Write out/animation.gif (and out/animation.mp4 where imageio-ffmpeg is importable) of a run.

    Parameters
    ----------
    result : qauv.cosim.engine.results.Result
        The run's rows: the plant's pose and applied thrusts; the controller's reference where present.
    out : pathlib.Path
        The folder to write into.
    vehicle : dict
        x0, y0 (m), alpha (rad), delta (m, the hand-position distance), F_max (N).
    speed : float
        Simulated seconds per second of film (> 0).
    fps : float
        Frames per second of film (> 0).
    size : tuple of int
        Frame width and height in pixels.
    mp4 : bool
        Also write the MP4 when imageio-ffmpeg can be imported.

    Returns
    -------
    list of pathlib.Path
        The files written.
    """
    check_rate(speed, "--animate-speed")
    check_rate(fps, "--animate-fps")
    t = result.time
    missing = [n for n in POSE + THRUSTS if n not in result]
    if missing:
        raise MissingColumn(f"the animation needs the columns {', '.join(missing)}")
    times = frame_times(t[0], t[-1], speed, fps)
    rows = np.minimum(np.searchsorted(t, times - 1e-9), len(t) - 1)
    scene = _Scene(result, vehicle, size)
    frames, writer = [], _mp4_writer(out / "animation.mp4", (size[0], size[1] + LEGEND + CAPTION), fps) if mp4 else None
    palette = None
    for k in rows:
        rgb = scene.draw(k)
        if writer is not None:
            writer.send(rgb.tobytes())
        image = Image.fromarray(rgb)
        if palette is None:
            palette = _palette(image, scene.colours)
        frames.append(image.quantize(palette=palette, dither=Image.Dither.NONE))
    written = [out / "animation.gif"]
    frames[0].save(written[0], save_all=True, append_images=frames[1:], duration=round(1000 / fps), loop=0)
    if writer is not None:
        writer.close()
        written.append(out / "animation.mp4")
    scene.close()
    return written


def _palette(image: PILImage, colours: NDArray[np.float64]) -> PILImage:
    """One 'P' palette image for the film: the first frame's colours and the thrust colours of every frame."""
    strip = Image.fromarray(np.repeat((colours[None, :, :] * 255).astype(np.uint8), 4, axis=0))
    both = Image.new("RGB", (image.width + strip.width, image.height))
    both.paste(image, (0, 0))
    both.paste(strip, (image.width, 0))
    return both.quantize(colors=256, method=Image.Quantize.MEDIANCUT)


def _mp4_writer(path: Path, size: tuple[int, int], fps: float) -> Generator[None, bytes | None, None] | None:
    """A started imageio-ffmpeg frame writer (send RGB bytes, close()), or None when imageio-ffmpeg is missing."""
    try:
        import imageio_ffmpeg  # inside: an optional package (the MP4 is skipped without it)
    except ImportError:
        return None
    # (imageio-ffmpeg is untyped: pyright takes fps's default, 16, for its type; a float rate is what it takes)
    writer = imageio_ffmpeg.write_frames(str(path), size, fps=fps, macro_block_size=8, quality=7)  # pyright: ignore[reportArgumentType]
    writer.send(None)
    return writer


def _legend(figure: Figure, width: int) -> NDArray[np.uint8]:
    """The legend of the figure's lines as an (LEGEND, width, 3) uint8 strip, drawn once."""
    # (matplotlib's stubs give get_label() as object: a line's label is a str)
    handles = [h for h in figure.axes[0].get_lines() if not str(h.get_label()).startswith("_")]
    strip = plt.figure(figsize=(width / 100, LEGEND / 100), dpi=100)
    strip.legend(handles, [str(h.get_label()) for h in handles], loc="center", ncol=len(handles), fontsize=7,
                 frameon=False, title="ENU: x east, y north, z up; thrust green to red at F_max",
                 title_fontsize=7)
    strip.canvas.draw()
    # (the stubs give a figure's canvas as FigureCanvasBase: under Agg it is a FigureCanvasAgg, with buffer_rgba)
    image = np.asarray(strip.canvas.buffer_rgba())[:, :, :3].copy()  # pyright: ignore[reportAttributeAccessIssue]
    plt.close(strip)
    return image


def _font() -> FreeTypeFont:
    """matplotlib's DejaVu Sans Mono for Pillow, at 10 px."""
    return ImageFont.truetype(str(Path(matplotlib.get_data_path()) / "fonts/ttf/DejaVuSansMono.ttf"), 10)


def _colour(ratio: float) -> tuple[float, float, float, float]:
    """RGBA of a thrust arrow at |F| / F_max = ratio: green to red."""
    return (ratio, 1.0 - ratio, 0.0, 1.0)


class _Scene:
    """The figure and its artists, updated frame by frame (data only: no artist is made twice)."""

    def __init__(self, result: Result, vehicle: Mapping[str, float], size: tuple[int, int]) -> None:
        self.vehicle = vehicle
        pose = np.column_stack([result[n] for n in POSE])
        self.position = enu_vector(pose[:, :3])
        self.attitude = pose[:, 3:]
        self.thrust = np.column_stack([result[n] for n in THRUSTS])
        self.time = result.time
        self.reference = enu_vector(np.column_stack([result[n] for n in REFERENCE])) \
            if all(n in result for n in REFERENCE) else None
        self.colours = np.array([_colour(r) for r in np.linspace(0, 1, 64)])
        self.figure = plt.figure(figsize=(size[0] / 100, size[1] / 100), dpi=100)
        ax = self.ax = self.figure.add_subplot(projection="3d")
        self.figure.subplots_adjust(0, 0, 1, 1)
        for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
            axis.set_ticks([])
        ax.set_box_aspect((1, 1, 1), zoom=1.15)  # pyright: ignore[reportArgumentType]  # untyped: pyright takes int from zoom=1
        if self.reference is not None:
            every = max(1, len(self.reference) // 2000)
            ax.plot(*self.reference[::every].T, color="0.55", lw=1, ls="--", label="reference")
        self.trail, = ax.plot([], [], [], color="tab:blue", lw=1.2, label="trail")
        self.arms = [ax.plot([], [], [], color="0.15", lw=3)[0] for _ in range(2)]
        self.hand, = ax.plot([], [], [], "o", color="tab:green", ms=4, label="hand position")
        self.target, = ax.plot([], [], [], "x", color="tab:red", ms=6, label="reference point")
        self.arrows = [ax.plot([], [], [], color="k", lw=2.5)[0] for _ in range(4)]
        self.legend = _legend(self.figure, size[0])
        self.font = _font()
        step = (self.time[-1] - self.time[0]) / max(len(self.time) - 1, 1)
        self.trail_rows = max(1, int(round(0.5 / step))) if step > 0 else 1  # a trail point every 0.5 s

    def draw(self, k: int) -> NDArray[np.uint8]:
        """The frame at row k as an (height, width, 3) uint8 array."""
        v = self.vehicle
        p = self.position[k]
        # (the row unpacks to phi, theta, psi; pyright takes a starred array for every positional parameter)
        arms, directions, hand = body_points(*self.attitude[k], v["x0"], v["y0"], v["alpha"], v["delta"])  # pyright: ignore[reportCallIssue]
        arms, directions, hand = enu_vector(arms) + p, enu_vector(directions), enu_vector(hand) + p
        # (set_data_3d: the stubs give Axes3D.plot's lines as Line2D; on a 3-D Axes they are Line3D)
        for line, (i, j) in zip(self.arms, ((0, 2), (1, 3))):  # the X: front-starboard to aft-port, and so on
            line.set_data_3d(*np.column_stack([arms[i], arms[j]]))  # pyright: ignore[reportAttributeAccessIssue]
        self.hand.set_data_3d([hand[0]], [hand[1]], [hand[2]])  # pyright: ignore[reportAttributeAccessIssue]
        if self.reference is not None:
            self.target.set_data_3d(*self.reference[k, :, None])  # pyright: ignore[reportAttributeAccessIssue]
        ratio = saturation(self.thrust[k], v["F_max"])
        for arrow, start, d, F, r in zip(self.arrows, arms, directions, self.thrust[k], ratio):
            arrow.set_data_3d(*np.column_stack([start, start + d * ARROW * F / v["F_max"]]))  # pyright: ignore[reportAttributeAccessIssue]
            arrow.set_color(_colour(r))
        first = int(np.searchsorted(self.time, self.time[k] - TRAIL))
        trail = self.position[first:k + 1:self.trail_rows]
        self.trail.set_data_3d(*trail.T)  # pyright: ignore[reportAttributeAccessIssue]
        ax = self.ax
        ax.set_xlim(p[0] - HALF_WIDTH, p[0] + HALF_WIDTH)
        ax.set_ylim(p[1] - HALF_WIDTH, p[1] + HALF_WIDTH)
        ax.set_zlim(p[2] - HALF_WIDTH, p[2] + HALF_WIDTH)
        self.figure.canvas.draw()
        caption = (f"t = {self.time[k]:6.1f} s   ENU ({p[0]:6.2f}, {p[1]:6.2f}, {p[2]:6.2f}) m   |F|/F_max "
                   + " ".join(f"{r:.2f}" for r in ratio))
        # (buffer_rgba: the canvas is a FigureCanvasAgg, as in _legend)
        return np.vstack([self.legend, np.asarray(self.figure.canvas.buffer_rgba())[:, :, :3], self._caption(caption)])  # pyright: ignore[reportAttributeAccessIssue]

    def _caption(self, text: str) -> NDArray[np.uint8]:
        """A strip of CAPTION pixels with `text`, drawn by Pillow (matplotlib's text costs more than the scene)."""
        strip = Image.new("RGB", (self.legend.shape[1], CAPTION), "white")
        ImageDraw.Draw(strip).text((4, 2), text, fill="black", font=self.font)
        return np.asarray(strip)

    def close(self) -> None:
        """Close the figure."""
        plt.close(self.figure)
