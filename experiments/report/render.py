"""``fenceless render RUN_DIR``: an episode's trace as a short top-view animation (GIF).

Made from the run folder's saved files only (``trace.csv``; ``summary.json`` for the sensor
layout, the zone fields and the title) and the static geometry shipped with the package (the
URDFs: fixture and pedestal footprints, the robot's links, the worker's body); nothing is
simulated. A frame (seen from above, x right, y up, a 1 m scale bar) shows:

- the fixtures (table, feeders, posts) and the pedestal as grey outlines, the arm's sweep
  circle (stretched out, capsule radius included) dashed, the zone radii when there are fields;
- each sensor: its pose (a dot), its field of view at its maximum range (faint outline: a
  scanner's 270 deg fan, a range sensor's beam) and, filled, the part of it free of echoes up to
  the latest reported range (the trace keeps the nearest range only, not its direction);
- the arm's links as lines of their capsule width at the traced joints (the quill a disc),
  coloured by the override (green 1 -> red 0), the tool a black dot;
- each worker: the footprint of the body's fixed links along the heading (the simulator's rule:
  the velocity's direction above 0.05 m/s, else held), the path so far, and each arm as a line
  from the shoulder to the traced fingertip;
- t, override, separation and contact; during a contact the worker, a halo round the arm, the
  frame's border and the text are red.

Headless (Agg). The static layer is drawn once and restored for each frame, on which only the
moving artists are drawn (blitting); the status line is drawn with Pillow, every frame is mapped
to one shared palette and Pillow writes the GIF as ``PillowWriter`` does (no ffmpeg). That is ~7x
faster than ``FuncAnimation.save`` with ``PillowWriter``, which draws every artist twice a frame:
a 30 s episode (300 frames) takes ~2.5 s of CPU, plus ~1.5 s of imports once per process.
"""

from __future__ import annotations

import functools
import math
import multiprocessing
import os
import tempfile
from collections.abc import Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import Any, cast

import numpy as np

from fenceless.experiments.errors import ScenarioError
from fenceless.experiments.report.topview import (
    cell_of,
    cell_outlines,
    headings,
    read_run,
    robot_geometry,
    worker_geometry,
    worker_prefixes,
    zone_fields,
)

ANIMATION_FILE = "episode.gif"
FRAME_PX = 640
DEFAULT_FPS = 10
DEFAULT_EVERY = 5  # trace rows per frame: at the 50 Hz trace and 10 fps, real time
MAX_HALF_VIEW_M = 4.0
POOL_MIN_FRAMES = 600  # ~5 s of frames: fewer are rendered in the batch process
STATUS_Y = 0.07  # the status line, from the top of the frame
ZONE_STYLE = {"protective": "tab:red", "slow": "tab:orange", "warning": "gold"}
IN_VIEW_ZONES = ("protective", "slow")  # the view is widened to show these (warning: maybe cut)
SENSOR_COLOUR = {"scanner": "tab:blue", "ultrasonic": "tab:purple"}


class _Scene:
    """The figure: static artists drawn once, the animated ones updated and drawn per frame."""

    def __init__(
        self,
        tr: dict[str, np.ndarray],
        summary: Mapping[str, Any],
        half_view_m: float | None = None,
    ) -> None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from matplotlib import patches

        self.tr, self.patches = tr, patches
        self.animated: list[Any] = []
        cell = cell_of(summary)
        kin, joints, radii, sweep = robot_geometry(cell)
        self.kin, self.joints = kin, joints
        self.cmap = plt.get_cmap("RdYlGn")
        outlines = list(cell_outlines(cell))
        fields = zone_fields(summary.get("safeguard_settings"))
        sensors = [s for s in summary.get("sensor_layout") or [] if isinstance(s, dict)]
        self.fig = fig = plt.figure(figsize=(FRAME_PX / 100, FRAME_PX / 100), dpi=100)
        side = 0.91
        self.ax = ax = fig.add_axes((0.5 - side / 2, 0.0, side, side))
        ax.set_axis_off()
        ax.set_aspect("equal")
        half = (
            self._half_view(outlines, sensors, fields, sweep)
            if half_view_m is None
            else half_view_m
        )
        ax.set_xlim(-half, half)
        ax.set_ylim(-half, half)
        frame = patches.Rectangle((-half, -half), 2 * half, 2 * half, fc="none", ec="0.6")
        ax.add_patch(frame)
        for poly in outlines:
            ax.add_patch(patches.Polygon(poly, closed=True, fc="0.92", ec="0.45", lw=0.8))
        axis = (float(kin.base_axis_xy[0]), float(kin.base_axis_xy[1]))
        ax.add_patch(patches.Circle(axis, sweep, fill=False, ec="0.5", ls="--", lw=0.8))
        labels = [("arm sweep", "0.5"), *self._zones(fields)]
        self.beams = [b for s in sensors if (b := self._sensor(s)) is not None]
        border = patches.Rectangle((-half, -half), 2 * half, 2 * half, fc="none", ec="red", lw=6)
        self.border = self._dyn(ax.add_patch(border))
        self.body_poly, self.shoulders = worker_geometry()
        self.people = [self._person(pre) for pre in worker_prefixes(tr)]
        self.set_trace(tr)
        # The SCARA's quill is a disc at the J3 axis (its capsule is vertical); every other
        # capsule a line as wide as its diameter.
        self.scara = kin.scara is not None
        lines = radii[:2] if self.scara else radii
        widths = 2 * lines * side * FRAME_PX / (2 * half) * 72 / 100  # diameters [pt]
        line = functools.partial(ax.plot, [], [], solid_capstyle="round")
        self.halo = [self._dyn(line(color="red", lw=w + 5)[0]) for w in widths]
        self.links = [self._dyn(line(lw=w)[0]) for w in widths]
        quill = patches.Circle((0, 0), float(radii[-1]), ec="k", lw=0.6)
        self.quill = self._dyn(ax.add_patch(quill))
        self.quill.set_visible(self.scara)
        self.tool = self._dyn(ax.plot([], [], "o", color="k", ms=2.5)[0])
        ax.plot([-half + 0.2, -half + 1.2], [-half + 0.2] * 2, color="k", lw=2)
        ax.text(-half + 0.7, -half + 0.27, "1 m", ha="center", fontsize=8)
        labels.append(("arm colour: override 1 (green) to 0 (red)", "0.3"))
        for k, (text, colour) in enumerate(labels):
            ax.text(0.99, 0.015 + 0.03 * k, text, color=colour, ha="right", fontsize=7,
                    transform=ax.transAxes)  # fmt: skip
        title = "episode"
        if summary:
            title = " / ".join(str(summary.get(k, "?")) for k in ("scenario", "safeguard"))
            title += f" / seed {summary.get('seed', '?')}"
        fig.text(0.5, 0.967, title, ha="center", va="center", fontsize=11)
        self.canvas = cast(Any, fig.canvas)  # Agg's
        self.canvas.draw()  # the static layer (animated artists are skipped)
        self.background = self.canvas.copy_from_bbox(fig.bbox)
        self.font, self.palette = _status_font(), self._palette()
        self.status = ("", "black")

    def set_trace(self, tr: dict[str, np.ndarray]) -> None:
        """Draw from the trace ``tr`` (the same columns, e.g. more rows of a live episode)."""
        q = np.column_stack([tr[f"q_{j}"] for j in self.joints])
        self.tr = tr
        self.segments = np.array([self.kin.link_segments(qi)[:, :, :2] for qi in q])
        self.yaws = {}
        for pre in worker_prefixes(tr):
            vx, vy = tr.get(f"{pre}vx"), tr.get(f"{pre}vy")
            self.yaws[pre] = (
                headings(vx, vy, t=tr["t"]) if vx is not None and vy is not None else 0 * tr["t"]
            )

    def _dyn(self, artist: Any) -> Any:
        artist.set_animated(True)
        self.animated.append(artist)
        return artist

    def _zones(self, fields: Mapping[str, Any] | None) -> list[tuple[str, str]]:
        """Draw the zone circles; their legend lines."""
        out: list[tuple[str, str]] = []
        if fields is None:
            return out
        cx, cy = (float(v) for v in fields.get("axis_xy_m") or (0.0, 0.0))
        for zone, colour in ZONE_STYLE.items():
            r = fields.get(f"{zone}_radius_m")
            if isinstance(r, int | float) and r > 0:
                circle = self.patches.Circle((cx, cy), r, fill=False, ec=colour, ls="--", lw=1.2)
                self.ax.add_patch(circle)
                out.append((f"{zone} {r:.2f} m", colour))
        return out

    def _sensor(self, s: Mapping[str, Any]) -> tuple[Any, str, float] | None:
        """Draw a sensor's pose and field of view; its free-space wedge, range column, max
        range."""
        colour = SENSOR_COLOUR.get(str(s.get("kind")), "tab:gray")
        xy = (float(s["position_m"][0]), float(s["position_m"][1]))
        a0 = float(s["yaw_deg"]) - float(s["fov_deg"]) / 2
        a1, rmax = a0 + float(s["fov_deg"]), float(s["max_range_m"])
        wedge = self.patches.Wedge
        self.ax.add_patch(wedge(xy, rmax, a0, a1, fill=False, ec=colour, lw=0.5, alpha=0.3))
        self.ax.plot(*xy, "o", color=colour, ms=4)
        column = f"range_{s['name']}"
        if column not in self.tr:
            return None
        free = wedge(xy, rmax, a0, a1, fc=colour, ec=colour, lw=0.6, alpha=0.15)
        return self._dyn(self.ax.add_patch(free)), column, rmax

    def _person(self, pre: str) -> tuple[str, Any, Any, list[tuple[Any, str]]]:
        """Worker ``pre``'s artists: prefix, trail, body, (arm line, hand column)."""
        tr, hand = self.tr, "hand_" if pre == "worker_" else f"{pre}hand_"
        trail = self._dyn(self.ax.plot([], [], color="teal", ls=":", lw=1.2)[0])
        body = self.patches.Polygon(self.body_poly, closed=True, fc="tab:cyan", ec="k", lw=0.8)
        body = self._dyn(self.ax.add_patch(body))
        arm = functools.partial(self.ax.plot, [], [], color="saddlebrown", lw=2, marker="o", ms=3)
        cols = [c for c in (f"{hand}left", f"{hand}right") if f"{c}_x" in tr]
        return pre, trail, body, [(self._dyn(arm(markevery=[1])[0]), c) for c in cols]

    def _half_view(
        self, outlines: list[np.ndarray], sensors: list[dict[str, Any]], fields: Any, sweep: float
    ) -> float:
        """Half the side of the square view [m]: everything static, the workers' paths near the
        cell and the :data:`IN_VIEW_ZONES`, at most :data:`MAX_HALF_VIEW_M`."""
        pts = [np.vstack(outlines), np.array([[sweep, sweep]])]
        pts += [np.array([s["position_m"][:2]]) for s in sensors]
        for pre in worker_prefixes(self.tr):
            xy = np.column_stack([self.tr[f"{pre}x"], self.tr[f"{pre}y"]])
            pts.append(xy[np.all(np.abs(xy) < MAX_HALF_VIEW_M, axis=1)])
        if fields is not None:
            r = max(float(fields.get(f"{z}_radius_m") or 0.0) for z in IN_VIEW_ZONES)
            c = np.abs(np.asarray(fields.get("axis_xy_m") or (0.0, 0.0), dtype=float))
            pts.append(c[None, :] + r)
        extent = max(float(np.abs(p).max()) for p in pts if p.size)
        return min(MAX_HALF_VIEW_M, extent + 0.3)

    def update(self, i: int) -> None:
        """Set the animated artists (and the status line) to trace row ``i``."""
        tr = self.tr
        s = float(np.clip(tr["override"][i], 0.0, 1.0))
        contact = bool(tr["contact"][i] > 0)
        colour = self.cmap(s)
        for k, (line, halo) in enumerate(zip(self.links, self.halo, strict=True)):
            seg = self.segments[i, k]
            line.set_data(seg[:, 0], seg[:, 1])
            line.set_color(colour)
            halo.set_data(seg[:, 0], seg[:, 1])
            halo.set_visible(contact)
        if self.scara:
            self.quill.set_center(tuple(self.segments[i, 2, 0]))
            self.quill.set_facecolor(colour)
        self.tool.set_data([tr["tool_x"][i]], [tr["tool_y"][i]])
        for patch, column, rmax in self.beams:
            r = float(tr[column][i])
            patch.set_visible(math.isfinite(r) and 0 < r < rmax)
            patch.set_radius(r if patch.get_visible() else rmax)
        for pre, trail, body, arms in self.people:
            yaw = self.yaws[pre]
            xy = np.array([tr[f"{pre}x"][i], tr[f"{pre}y"][i]])
            c, sn = math.cos(yaw[i]), math.sin(yaw[i])
            rot = np.array([[c, -sn], [sn, c]])
            body.set_xy(self.body_poly @ rot.T + xy)
            body.set_facecolor("red" if contact else "tab:cyan")
            trail.set_data(tr[f"{pre}x"][: i + 1], tr[f"{pre}y"][: i + 1])
            for k, (line, col) in enumerate(arms):
                sh = rot @ self.shoulders[k] + xy
                line.set_data([sh[0], tr[f"{col}_x"][i]], [sh[1], tr[f"{col}_y"][i]])
        self.border.set_visible(contact)
        self.status = (
            f"t {tr['t'][i]:6.2f} s   override {s:.2f}   separation "
            f"{float(tr['separation_m'][i]):5.2f} m   " + ("CONTACT" if contact else "no contact"),
            "red" if contact else "black",
        )

    def _rgb(self) -> Any:
        """The canvas as a Pillow RGB image (a copy)."""
        from PIL import Image

        size = self.canvas.get_width_height()
        buf = self.canvas.buffer_rgba()
        return Image.frombuffer("RGBA", size, buf, "raw", "RGBA", 0, 1).convert("RGB")

    def frame(self, i: int) -> Any:
        """Row ``i`` as a palette image: the static layer restored, the animated artists drawn."""
        from PIL import Image

        return self.image(i).quantize(palette=self.palette, dither=Image.Dither.NONE)

    def image(self, i: int) -> Any:
        """Row ``i`` as an RGB image (Pillow): the static layer restored, the animated artists
        and the status line drawn."""
        from PIL import ImageDraw

        self.update(i)
        self.canvas.restore_region(self.background)
        for artist in self.animated:
            self.fig.draw_artist(artist)
        im = self._rgb()
        text, colour = self.status  # Pillow's text: ~20x faster than matplotlib's here
        xy = (im.width / 2, STATUS_Y * im.height)
        ImageDraw.Draw(im).text(xy, text, font=self.font, fill=colour, anchor="mm")
        return im

    def _palette(self) -> Any:
        """One palette for every frame (so the GIF's frames differ only where pixels change):
        the static layer's 200 main colours and those the animated artists use."""
        from matplotlib.colors import to_rgb
        from PIL import Image

        still = self._rgb().quantize(200, method=Image.Quantize.FASTOCTREE)
        colours = list(still.getpalette() or [])[: 3 * 200]
        extra = [self.cmap(x) for x in np.linspace(0.0, 1.0, 24)]
        extra += [*ZONE_STYLE.values(), *SENSOR_COLOUR.values(), "red", "tab:cyan"]
        extra += ["saddlebrown", "teal", "black", "white", "0.3", "0.6"]
        for c in extra:
            colours += [round(255 * v) for v in to_rgb(c)]
        pal = Image.new("P", (1, 1))
        pal.putpalette(colours[: 3 * 255])
        return pal


class LiveTopView:
    """The top view of an episode as it runs, one RGB frame at a time (the drawing of
    :func:`render_episode`, from the trace so far; ``fenceless.gym``'s ``rgb_array`` mode).

    The view is fixed at the first frame (the static layout and where the workers are then).

    Args:
        summary: what :func:`render_episode` reads from ``summary.json``: ``sensor_layout``,
            ``safeguard_settings`` (zone fields), ``scenario``, ``safeguard``, ``seed``.
    """

    def __init__(self, summary: Mapping[str, Any]) -> None:
        self.summary = dict(summary)
        self._scene: _Scene | None = None

    def frame(self, tr: dict[str, np.ndarray]) -> np.ndarray:
        """The last row of the trace columns ``tr`` as an (H, W, 3) uint8 array."""
        if self._scene is None:
            self._scene = _Scene(tr, self.summary)
        else:
            self._scene.set_trace(tr)
        return np.asarray(self._scene.image(len(tr["t"]) - 1), dtype=np.uint8)

    def close(self) -> None:
        """Release the figure (safe to call twice)."""
        if self._scene is not None:
            import matplotlib.pyplot as plt

            plt.close(self._scene.fig)
            self._scene = None


def _status_font() -> Any:
    """The status line's font: matplotlib's DejaVu Sans Mono, loaded by Pillow."""
    from matplotlib import font_manager
    from PIL import ImageFont

    path = font_manager.findfont(font_manager.FontProperties(family="DejaVu Sans Mono"))
    return ImageFont.truetype(path, 12)


def render_episode(
    run_dir: str | Path,
    out: str | Path | None = None,
    fps: int = DEFAULT_FPS,
    every: int = DEFAULT_EVERY,
) -> Path:
    """Render a run folder's trace as a GIF; returns its path.

    Args:
        run_dir: the run folder (``trace.csv``, ``summary.json``).
        out: the GIF (default ``RUN_DIR/episode.gif``); written atomically.
        fps: frames per second of the animation.
        every: one frame per ``every`` trace rows (rows 0, every, 2 every, ...).

    Raises:
        ScenarioError: bad ``fps``/``every``, ``out`` not a ``.gif``, no such folder, no
            trace, missing columns.
    """
    for name, v in (("fps", fps), ("every", every)):
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise ScenarioError(f"{name} = {v!r}, expected an integer >= 1")
    run_dir = Path(run_dir)
    target = run_dir / ANIMATION_FILE if out is None else Path(out)
    if target.suffix.lower() != ".gif":
        raise ScenarioError(
            f"--out {str(target)!r}: expected a .gif file (MP4 would need ffmpeg, which "
            "fenceless does not require)"
        )
    tr, summary = read_run(run_dir)
    import matplotlib.pyplot as plt

    scene = _Scene(tr, summary)
    try:
        frames = [scene.frame(i) for i in range(0, len(tr["t"]), every)]
    finally:
        plt.close(scene.fig)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".gif")
    os.close(fd)
    try:
        frames[0].save(
            tmp,
            format="GIF",
            save_all=True,
            append_images=frames[1:],
            duration=round(1000 / fps),
            loop=0,
        )
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return target


def _render_one(run_dir: Path) -> str | None:
    """Render ``run_dir``'s GIF; the error's one line if it fails (for a pool)."""
    try:
        render_episode(run_dir)
    except Exception as exc:
        return f"{type(exc).__name__}: {' '.join(str(exc).split())}"
    return None


def stale(run_dir: Path) -> bool:
    """Whether ``run_dir`` has a trace and no GIF at least as new as its trace and summary."""
    run_dir = Path(run_dir)
    gif, sources = run_dir / ANIMATION_FILE, [run_dir / "trace.csv", run_dir / "summary.json"]
    if not sources[0].is_file():
        return False
    newest = max(p.stat().st_mtime_ns for p in sources if p.is_file())
    return not gif.is_file() or gif.stat().st_mtime_ns < newest


def render_folders(run_dirs: Sequence[Path], workers: int = 1) -> dict[Path, str]:
    """Render each folder's ``episode.gif`` (default frame rate and size); returns the
    failures' messages (a GIF that fails is reported, not raised: no result depends on it).

    In this process, or in ``workers`` local processes (started like the episodes' workers)
    when there are more than :data:`POOL_MIN_FRAMES` frames in all: a process's start-up
    (importing matplotlib and the kinematics, ~1-2 s) costs more than a few short GIFs.
    """
    from fenceless.experiments.batch.executors import START_METHOD, die_with_parent

    dirs = [Path(d) for d in run_dirs]
    frames = 0
    for d in (d for d in dirs if (d / "trace.csv").is_file()):
        with (d / "trace.csv").open("rb") as f:
            frames += sum(1 for _ in f) // DEFAULT_EVERY
    if workers <= 1 or len(dirs) <= 1 or frames <= POOL_MIN_FRAMES:
        errors = [_render_one(d) for d in dirs]
    else:
        ctx = multiprocessing.get_context(START_METHOD)
        try:
            with ProcessPoolExecutor(
                min(workers, len(dirs)),
                mp_context=ctx,
                initializer=die_with_parent,
                initargs=(os.getpid(),),
            ) as pool:
                errors = list(pool.map(_render_one, dirs))
        except BrokenProcessPool as exc:  # a process died in native code
            errors = [f"BrokenProcessPool: {exc}"] * len(dirs)
    return {d: e for d, e in zip(dirs, errors, strict=True) if e is not None}
