"""Rendered trials: the simulated arm seen from the front, the ring of targets, the commands.

A result folder holds the 40 Hz trajectory of each trial but not the joint angles, so a trial is
re-simulated: trials are deterministic (the same scenario, trial spec and keyed generator give
the same numbers), and the joint positions are recorded at every physics step through MuJoCo's
control callback, which reads the state and never changes it. The re-simulated TCP is checked
against the logged one; a folder written by another version of the simulation is rendered all
the same, with a warning naming the deviation.

Drawn in each frame: the arm; the ring's targets as discs in the ring plane (the active one
highlighted); markers for the human's command ``u_h``, the robot's command ``u_r`` and the
blended command ``u`` (from the log); a caption with arbiter, gamma, ring and time.

Offscreen OpenGL is needed (``MUJOCO_GL=egl`` with Mesa, or ``osmesa``); without it the render
commands fail with one message, and nothing else in fittsbench needs a display. Pillow writes
PNG and GIF, imageio with imageio-ffmpeg writes MP4 (the ``render`` extra).
"""

from __future__ import annotations

import os
import sys

# MuJoCo picks its OpenGL backend when it is first imported. Without a display the default
# (GLFW) cannot make a context, so a headless machine gets EGL unless the user chose a backend.
if (
    "mujoco" not in sys.modules
    and not os.environ.get("MUJOCO_GL")
    and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
):
    os.environ["MUJOCO_GL"] = "egl"

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from fittsbench.core.errors import FittsbenchError, ResultsError


class RenderError(FittsbenchError):
    """Rendering is unavailable here (no OpenGL, a missing optional package) or badly asked."""


_GL_HELP = (
    "offscreen rendering needs OpenGL: on Debian/Ubuntu install Mesa's EGL "
    "(apt-get install libegl1 libgl1-mesa-dri) and set MUJOCO_GL=egl, or OSMesa "
    "(apt-get install libosmesa6) and set MUJOCO_GL=osmesa; nothing else in fittsbench needs it"
)


def _gl_error(err: BaseException) -> RenderError:
    backend = os.environ.get("MUJOCO_GL") or "glfw (default)"
    detail = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
    return RenderError(f"cannot render (MUJOCO_GL={backend}: {detail}); {_GL_HELP}")


try:
    import mujoco
except (ImportError, AttributeError, RuntimeError, OSError) as _err:  # a broken GL backend
    raise _gl_error(_err) from None

from fittsbench.config.scenario import Scenario  # noqa: E402 (after the GL backend is chosen)
from fittsbench.runner.executor import expand_trials, trial_rng  # noqa: E402 (after the GL backend is chosen)
from fittsbench.sim.task import RingGeometry  # noqa: E402 (after the GL backend is chosen)
from fittsbench.sim.trial import TrialEnvironment, run_trial  # noqa: E402 (after the GL backend is chosen)

#: Marker colours (RGBA) shared by the rendering and the trajectory plots.
COLORS: dict[str, tuple[float, float, float, float]] = {
    "human": (0.16, 0.42, 0.95, 1.0),
    "robot": (0.10, 0.70, 0.30, 1.0),
    "blended": (0.90, 0.12, 0.15, 1.0),
    "target": (0.55, 0.55, 0.60, 0.45),
    "active": (1.00, 0.62, 0.05, 0.95),
}
MARKER_RADIUS_M = 0.006
CAMERA_TURN_DEG = -35.0  # to the robot's right of straight on
CAMERA_ELEVATION_DEG = -10.0
TRAIL_S = 1.5  # seconds of the blended command's path shown in the inset
MIN_SIZE_PX, MAX_SIZE_PX = 16, 4096
FORMATS = (".gif", ".mp4", ".png")
TCP_TOLERANCE_M = 1e-6


@dataclass(frozen=True)
class TrialReplay:
    """A trial of a result folder, re-simulated.

    Attributes:
        scenario: the folder's scenario.
        trial: the trial number.
        info: the trial's row of ``trials.parquet`` (arbiter, participant, ring, gamma, ...).
        ring: the trial's ring geometry.
        log: the trial's 40 Hz trajectory (``trajectories.parquet`` rows), sorted by time.
        state_t_s: times of the recorded joint positions [s] (every physics step).
        qpos: (n, nq) joint positions [rad] at ``state_t_s``.
        tcp_deviation_m: largest distance between the re-simulated and the logged TCP [m].
        env: the simulation environment (its model is the one drawn).
    """

    scenario: Scenario
    trial: int
    info: dict[str, Any]
    ring: RingGeometry
    log: pd.DataFrame
    state_t_s: np.ndarray
    qpos: np.ndarray
    tcp_deviation_m: float
    env: TrialEnvironment

    @property
    def duration_s(self) -> float:
        """Time of the last logged sample [s]."""
        return float(self.log["t_s"].iloc[-1])

    def qpos_at(self, t_s: float) -> np.ndarray:
        """Joint positions [rad] at trial time ``t_s`` (the last physics step at or before it)."""
        return self.qpos[_last_at(self.state_t_s, t_s)]


@dataclass(frozen=True)
class FrameState:
    """What one frame shows, at trial time ``t_s`` [s]; 2-D points are ring-plane offsets [m]."""

    t_s: float
    qpos: np.ndarray
    u_h: np.ndarray
    u_r: np.ndarray
    u: np.ndarray
    active: int
    movement: int  # 1-based index of the movement under way


@dataclass(frozen=True)
class RenderSummary:
    """What ``render_trial`` wrote."""

    out: Path
    n_frames: int
    fps: float
    duration_s: float
    tcp_deviation_m: float
    warning: str | None


def replay_trial(folder: Path, trial: int) -> TrialReplay:
    """Re-simulate ``trial`` of a result folder, recording the joint positions.

    Raises:
        ResultsError: for a folder or trial that cannot be read.
    """
    from fittsbench.report.trajectory_plots import load_trajectory
    from fittsbench.runner.session import scenario_from_manifest

    scenario = scenario_from_manifest(folder)
    loaded = load_trajectory(folder, trial)
    info, log = loaded.info, loaded.log
    try:
        specs = expand_trials(scenario)
        env = TrialEnvironment(scenario)
    except FittsbenchError as err:
        raise ResultsError(
            f"{folder}: cannot re-simulate its trials with this fittsbench: {err}"
        ) from None
    if not 0 <= trial < len(specs):
        raise ResultsError(f"--trial: the scenario of {folder} has trials 0..{len(specs) - 1}")
    spec = specs[trial]
    times: list[float] = []
    states: list[np.ndarray] = []

    def record(t_s: float, qpos: np.ndarray) -> None:
        # The start posture, then the posture after every control step's physics; a trial
        # simulated again with contacts on starts again from its start.
        if times and t_s <= times[-1]:
            times.clear()
            states.clear()
        times.append(t_s)
        states.append(qpos.copy())

    run_trial(env, spec, trial_rng(scenario, spec), on_step=record)
    t = np.asarray(times)
    q = np.asarray(states)
    dev = tcp_deviation(env, log, t, q)
    return TrialReplay(scenario, trial, info, env.rings[spec.ring_index], log, t, q, dev, env)


def _last_at(times: np.ndarray, t_s: float) -> int:
    """Index of the last of ``times`` at or before ``t_s`` (0 before the first)."""
    return max(int(np.searchsorted(times, t_s + 1e-9, side="right")) - 1, 0)


def tcp_deviation(
    env: TrialEnvironment, log: pd.DataFrame, state_t_s: np.ndarray, qpos: np.ndarray
) -> float:
    """Largest distance [m] between the TCP of the recorded joint positions and the logged TCP."""
    model = env.robot.model
    d = mujoco.MjData(model)
    site = env.robot.tcp_site_id
    logged = log[["tcp_x", "tcp_y", "tcp_z"]].to_numpy()
    dev = 0.0
    for t_s, p in zip(log["t_s"].to_numpy(), logged, strict=True):
        d.qpos[:] = qpos[_last_at(state_t_s, float(t_s))]
        mujoco.mj_kinematics(model, d)
        dev = max(dev, float(np.linalg.norm(d.site_xpos[site] - p)))
    return dev


def frame_times(duration_s: float, fps: float) -> np.ndarray:
    """Frame times [s] from 0 to ``duration_s`` (the last frame at the end)."""
    n = math.floor(duration_s * fps + 1e-9) + 1
    t = np.arange(n) / fps
    if t[-1] < duration_s - 1e-9:
        t = np.append(t, duration_s)
    return t


def frame_state(replay: TrialReplay, t_s: float) -> FrameState:
    """The arm and the commands at ``t_s`` (commands interpolated between log samples)."""
    log = replay.log
    ts = log["t_s"].to_numpy()

    def point(prefix: str) -> np.ndarray:
        return np.array(
            [
                np.interp(t_s, ts, log[f"{prefix}_y"].to_numpy()),
                np.interp(t_s, ts, log[f"{prefix}_z"].to_numpy()),
            ]
        )

    active = int(log["target"].iloc[_last_at(ts, t_s)])
    order = list(replay.ring.order)
    movement = order.index(active) if active in order else 0
    return FrameState(
        t_s, replay.qpos_at(t_s), point("uh"), point("ur"), point("u"), active, max(movement, 1)
    )


# --- drawing -------------------------------------------------------------------------------


def _plane_rotation(ring: RingGeometry) -> np.ndarray:
    """Row-major 3x3 rotation whose z axis is the ring's normal (for discs in the plane)."""
    h = ring.basis[:, 0]
    v = ring.basis[:, 1]
    n = np.cross(h, v)
    return np.column_stack([h, v, n]).ravel()


class TrialRenderer:
    """Offscreen frames of one replayed trial, from a fixed camera in front of the arm."""

    def __init__(self, replay: TrialReplay, width: int = 640, height: int = 480) -> None:
        for name, value in (("width", width), ("height", height)):
            if not MIN_SIZE_PX <= value <= MAX_SIZE_PX:
                raise RenderError(
                    f"--{name}: {value} px is outside the valid range [{MIN_SIZE_PX}, {MAX_SIZE_PX}]"
                )
        self.replay = replay
        self.model = replay.env.robot.model
        # The offscreen framebuffer must hold the image (a visual setting: physics unaffected).
        vis = self.model.vis.global_
        vis.offwidth = max(vis.offwidth, width)
        vis.offheight = max(vis.offheight, height)
        self.data = mujoco.MjData(self.model)
        self.width, self.height = width, height
        try:
            self._renderer = mujoco.Renderer(self.model, height=height, width=width)
        except Exception as err:  # noqa: BLE001 - ImportError, AttributeError, FatalError by backend
            raise _gl_error(err) from None
        self.camera = self._front_camera()
        self._light()
        az, el = math.radians(self.camera.azimuth), math.radians(self.camera.elevation)
        forward = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), 0.0])
        forward /= np.linalg.norm(forward)
        # A vertical plane behind the base, facing the camera (a plane's normal is its z axis).
        up = np.array([0.0, 0.0, 1.0])
        self._backdrop_mat = np.column_stack([np.cross(up, -forward), up, -forward]).ravel()
        self._backdrop_pos = np.asarray(self.camera.lookat) + 1.6 * forward
        self._font = _font(max(10, height // 26))

    def close(self) -> None:
        """Release the OpenGL context."""
        self._renderer.close()

    def __enter__(self) -> TrialRenderer:  # noqa: PYI034 - a final class
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _front_camera(self) -> mujoco.MjvCamera:
        """A free camera in front of the arm (beyond the ring, looking back at the base),
        turned a little to the side and raised so the arm's depth stays readable."""
        ring = self.replay.ring
        normal = np.cross(ring.basis[:, 0], ring.basis[:, 1])
        outward = normal if float(np.dot(normal, ring.origin)) >= 0 else -normal
        cam = mujoco.MjvCamera()
        cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        # Between the ring and the base, a little below the ring: arm and ring both in view.
        lookat = ring.origin - 0.18 * outward
        lookat[2] = 0.85 * ring.origin[2]
        cam.lookat[:] = lookat
        # MuJoCo's free camera looks along (cos az, sin az) [deg]: towards the base is the
        # outward normal's azimuth + 180.
        cam.azimuth = math.degrees(math.atan2(outward[1], outward[0])) + 180.0 + CAMERA_TURN_DEG
        cam.elevation = CAMERA_ELEVATION_DEG
        cam.distance = 0.95 + 2.0 * ring.radius_m
        return cam

    def _light(self) -> None:
        """A brighter headlight than MuJoCo's default (the FR3 model has no lights)."""
        head = self.model.vis.headlight
        head.ambient[:] = 0.35
        head.diffuse[:] = 0.65
        head.specular[:] = 0.15

    def _add_geom(
        self,
        kind: int,
        size: tuple[float, float, float],
        pos: np.ndarray,
        mat: np.ndarray,
        rgba: tuple[float, float, float, float],
        emission: float = 0.4,
    ) -> None:
        """Append a decorative geom to the scene (drawn, never simulated)."""
        scene = self._renderer.scene
        if scene.ngeom >= scene.maxgeom:
            return
        geom = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(
            geom,
            kind,
            np.asarray(size, dtype=float),
            np.asarray(pos, dtype=float),
            mat,
            np.asarray(rgba, dtype=np.float32),
        )
        geom.emission = emission  # self-lit: readable whatever the headlight's angle
        scene.ngeom += 1

    def _decorate(self, state: FrameState) -> None:
        ring = self.replay.ring
        rot = _plane_rotation(ring)
        normal = rot.reshape(3, 3)[:, 2]
        toward_viewer = normal if float(np.dot(normal, ring.origin)) >= 0 else -normal
        eye = np.eye(3).ravel()
        # A floor and a backdrop, so the arm does not float in black.
        self._add_geom(
            mujoco.mjtGeom.mjGEOM_PLANE,
            (1.5, 1.5, 0.05),
            np.zeros(3),
            eye,
            (0.72, 0.73, 0.76, 1.0),
            emission=0.6,
        )
        self._add_geom(
            mujoco.mjtGeom.mjGEOM_PLANE,
            (3.0, 3.0, 0.05),
            self._backdrop_pos,
            self._backdrop_mat,
            (0.93, 0.94, 0.96, 1.0),
            emission=0.9,
        )
        half_thick = 0.0008
        for k, p in enumerate(ring.targets_2d):
            rgba = COLORS["active"] if k == state.active else COLORS["target"]
            self._add_geom(
                mujoco.mjtGeom.mjGEOM_CYLINDER,
                (0.5 * ring.width_m, half_thick, 0.0),
                ring.to_world(p),
                rot,
                rgba,
            )
        # Markers just in front of the ring plane, so the discs never hide them.
        lift = toward_viewer * (2.0 * half_thick + 0.25 * MARKER_RADIUS_M)
        r = MARKER_RADIUS_M
        for key, p, scale in (
            ("robot", state.u_r, 0.8),
            ("human", state.u_h, 0.8),
            ("blended", state.u, 1.0),
        ):
            self._add_geom(
                mujoco.mjtGeom.mjGEOM_SPHERE,
                (r * scale, 0.0, 0.0),
                ring.to_world(p) + lift,
                eye,
                COLORS[key],
            )

    def render(self, state: FrameState) -> np.ndarray:
        """One RGB frame, (height, width, 3) uint8, caption included."""
        self.data.qpos[:] = state.qpos
        mujoco.mj_kinematics(self.model, self.data)
        self._renderer.update_scene(self.data, camera=self.camera)
        self._decorate(state)
        image = self._renderer.render()
        return self._caption(image, state)

    def _inset(self, draw: Any, state: FrameState, box: tuple[int, int, int, int]) -> None:
        """The ring plane as the operator's display shows it: targets, the blended command's
        recent path and the three commands (horizontal axis to the right, vertical up)."""
        ring = self.replay.ring
        x0, y0, x1, y1 = box
        draw.rectangle(box, fill=(255, 255, 255, 225), outline=(150, 150, 155, 255))
        cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
        extent = 1.25 * (ring.radius_m + ring.width_m)
        scale = 0.5 * (x1 - x0) / extent  # px per m

        def px(p: np.ndarray) -> tuple[float, float]:
            x = float(np.clip(p[0], -extent, extent))
            y = float(np.clip(p[1], -extent, extent))
            return cx + scale * x, cy - scale * y

        r_t = max(2.0, 0.5 * ring.width_m * scale)
        for k, p in enumerate(ring.targets_2d):
            x, y = px(p)
            if k == state.active:
                fill = tuple(int(255 * c) for c in COLORS["active"][:3]) + (255,)
                draw.ellipse((x - r_t, y - r_t, x + r_t, y + r_t), fill=fill)
            else:
                draw.ellipse((x - r_t, y - r_t, x + r_t, y + r_t), outline=(120, 120, 128, 255))
        log = self.replay.log
        recent = log[(log["t_s"] <= state.t_s) & (log["t_s"] >= state.t_s - TRAIL_S)]
        trail = [px(np.array(p)) for p in recent[["u_y", "u_z"]].to_numpy()] + [px(state.u)]
        if len(trail) > 1:
            draw.line(trail, fill=(230, 40, 40, 110), width=1)
        r_m = max(2.0, 0.2 * r_t + 2.0)
        for key, p in (("robot", state.u_r), ("human", state.u_h), ("blended", state.u)):
            x, y = px(p)
            c = tuple(int(255 * v) for v in COLORS[key][:3]) + (255,)
            draw.ellipse((x - r_m, y - r_m, x + r_m, y + r_m), fill=c)

    def _caption(self, image: np.ndarray, state: FrameState) -> np.ndarray:
        from PIL import Image, ImageDraw

        info = self.replay.info
        n_moves = len(self.replay.ring.order) - 1
        top = (
            f"{info['arbiter']}   gamma = {float(info['gamma']):g}   ring {info['ring']} "
            f"(ID {float(info['id_bits']):.2f} bits)"
        )
        sub = (
            f"participant {int(info['participant'])}   trial {self.replay.trial}   "
            f"t = {state.t_s:5.2f} s   movement {state.movement}/{n_moves}"
        )
        img = Image.fromarray(image)
        draw = ImageDraw.Draw(img, "RGBA")
        font = self._font
        line_h = _text_height(draw, font) + 3
        draw.rectangle((0, 0, self.width, 2 * line_h + 6), fill=(255, 255, 255, 210))
        draw.text((6, 3), top, fill=(20, 20, 20), font=font)
        draw.text((6, 3 + line_h), sub, fill=(60, 60, 60), font=font)
        # Legend along the bottom edge, the ring-plane inset above its right end.
        y0 = self.height - line_h - 6
        side = int(min(0.42 * self.height, 0.36 * self.width))
        self._inset(draw, state, (self.width - side - 4, y0 - side - 4, self.width - 4, y0 - 4))
        draw.rectangle((0, y0, self.width, self.height), fill=(255, 255, 255, 200))
        x = 6
        dot = max(4, line_h // 3)
        for key, label in (
            ("human", "human u_h"),
            ("robot", "robot u_r"),
            ("blended", "blended u"),
            ("active", "active target"),
        ):
            c = tuple(int(255 * v) for v in COLORS[key][:3])
            cy = y0 + 3 + line_h // 2
            draw.ellipse((x, cy - dot, x + 2 * dot, cy + dot), fill=c)
            x += 2 * dot + 4
            draw.text((x, y0 + 3), label, fill=(30, 30, 30), font=font)
            x += int(draw.textlength(label, font=font)) + 12
        return np.asarray(img)


def _font(size: int) -> Any:
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # pragma: no cover - Pillow < 10.1 has no scalable default font
        return ImageFont.load_default()


def _text_height(draw: Any, font: Any) -> int:
    box = draw.textbbox((0, 0), "Ag", font=font)
    return int(box[3] - box[1])


# --- writing -------------------------------------------------------------------------------


def _need_pillow() -> None:
    try:
        import PIL  # noqa: F401
    except ImportError:
        raise RenderError(
            "rendering needs Pillow: in the fittsbench folder, pip install '.[render]'"
        ) from None


def _check_request(
    out: Path, frame: int | None, time_s: float | None, fps: float, width: int, height: int
) -> str:
    suffix = out.suffix.lower()
    if suffix not in FORMATS:
        raise RenderError(f"--out: {out.name!r} has no known format; valid: {', '.join(FORMATS)}")
    if frame is not None and time_s is not None:
        raise RenderError("give one of --frame or --time, not both")
    if (frame is not None or time_s is not None) and suffix != ".png":
        raise RenderError("--frame and --time make a still: give a .png --out")
    if not 1.0 <= fps <= 120.0:
        raise RenderError(f"--fps: {fps:g} is outside the valid range [1, 120]")
    if suffix == ".mp4" and (width % 2 or height % 2):
        raise RenderError(f"--width/--height: MP4 needs even sizes, got {width}x{height}")
    if suffix == ".mp4":
        try:
            import imageio.v2  # noqa: F401
            import imageio_ffmpeg  # noqa: F401
        except ImportError:
            raise RenderError(
                "MP4 needs imageio and imageio-ffmpeg: in the fittsbench folder, "
                "pip install '.[render]' (or write a .gif)"
            ) from None
    if not out.parent.exists():
        raise RenderError(f"--out: folder {out.parent} does not exist")
    return suffix


def render_trial(
    folder: Path,
    trial: int,
    out: Path,
    *,
    frame: int | None = None,
    time_s: float | None = None,
    fps: float = 20.0,
    width: int = 640,
    height: int = 480,
    progress: Callable[[int, int], None] | None = None,
    make_room: Callable[[], None] | None = None,
) -> RenderSummary:
    """Render ``trial`` of a result folder to a GIF, an MP4 or a PNG still.

    Args:
        folder: the result folder.
        trial: the trial number (``trial`` column of ``trials.parquet``).
        out: ``.gif``, ``.mp4`` or ``.png`` file.
        frame: for a still, the frame number at ``fps`` (0 = the start).
        time_s: for a still, the trial time [s] (default: the middle of the trial).
        fps: frames per second of the animation [Hz].
        width, height: image size [px].
        progress: called with (frames done, frames in all) while rendering.
        make_room: called once the new image is written beside ``out``, just before it takes
            ``out``'s name (``render --force`` moves an old image aside there, so a render that
            fails leaves the old image where it was).

    Raises:
        RenderError: no OpenGL, a missing optional package, or a bad request.
        ResultsError: a folder or trial that cannot be read.
    """
    suffix = _check_request(out, frame, time_s, fps, width, height)
    _need_pillow()
    replay = replay_trial(folder, trial)
    times = frame_times(replay.duration_s, fps)
    if suffix == ".png":
        if frame is not None:
            if not 0 <= frame < len(times):
                raise RenderError(
                    f"--frame: {frame} is outside the trial's frames 0..{len(times) - 1} at {fps:g} fps"
                )
            times = times[frame : frame + 1]
        else:
            t = 0.5 * replay.duration_s if time_s is None else time_s
            if not 0.0 <= t <= replay.duration_s + 1e-9:
                raise RenderError(
                    f"--time: {t:g} s is outside the trial [0, {replay.duration_s:.3f}] s"
                )
            times = np.array([t])
    warning = None
    if replay.tcp_deviation_m > TCP_TOLERANCE_M:
        warning = (
            f"the re-simulated TCP deviates from the logged one by up to "
            f"{replay.tcp_deviation_m * 1000:.3f} mm: this fittsbench simulates differently "
            f"from the one that wrote {folder}; the markers are the logged ones"
        )
    frames = []
    with TrialRenderer(replay, width, height) as renderer:
        for i, t in enumerate(times):
            frames.append(renderer.render(frame_state(replay, float(t))))
            if progress is not None:
                progress(i + 1, len(times))
    _write(out, suffix, frames, fps, make_room)
    return RenderSummary(out, len(frames), fps, replay.duration_s, replay.tcp_deviation_m, warning)


def _write(
    out: Path,
    suffix: str,
    frames: list[np.ndarray],
    fps: float,
    make_room: Callable[[], None] | None = None,
) -> None:
    from PIL import Image

    tmp = out.with_name(f".{out.name}.tmp{suffix}")
    try:
        if suffix == ".png":
            Image.fromarray(frames[0]).save(tmp, format="PNG", optimize=True)
        elif suffix == ".gif":
            images = [
                Image.fromarray(f).quantize(colors=128, method=Image.Quantize.MEDIANCUT)
                for f in frames
            ]
            step_ms = round(1000.0 / fps)
            durations = [step_ms] * len(images)
            durations[-1] = max(step_ms, 1500)  # hold the end before the loop restarts
            images[0].save(
                tmp,
                format="GIF",
                save_all=True,
                append_images=images[1:],
                duration=durations,
                loop=0,
                disposal=1,
            )
        else:
            import imageio.v2 as imageio

            hold = [frames[-1]] * round(1.5 * fps)
            with imageio.get_writer(
                tmp,
                format="FFMPEG",
                mode="I",
                fps=fps,
                codec="libx264",
                quality=7,
                macro_block_size=2,
                ffmpeg_log_level="error",
            ) as writer:
                for f in frames + hold:
                    writer.append_data(f)  # type: ignore[attr-defined]
        if make_room is not None:
            make_room()
        os.replace(tmp, out)
    except OSError as err:
        raise RenderError(f"--out: cannot write {out}: {err}") from None
    finally:
        if tmp.exists():
            tmp.unlink()
