"""Meshcat replay of a walk in the browser, through Pinocchio's MeshcatVisualizer.

The robot is drawn from the URDF's visual geometry (cylinders and spheres, the URDF colours).
The model swaps stance and swing legs at every impact; the picture must not. So on steps where
the model's stance leg is the *other* physical leg, the viewer shows the relabelled configuration
``R q`` rooted at the swing foot: the same physical pose, with each physical leg keeping its
colour for the whole walk. The stance foot advances along the ground from step to step, and
every footprint is drawn in the colour of the leg that made it.

:func:`export_walk_html` writes the animation as one self-contained HTML file (meshcat's viewer
and the scene inline) that plays from ``file://`` without a server. :func:`export_run_html` does
the same for a run (:func:`~biped_pin.walking.running.simulate_running`): in stance the stance
foot is pinned to the ground, in flight no foot is: the robot is placed from the world position
of the step's first-leg foot, which moves.
:func:`export_side_by_side_html` sets such replays side by side on one page, played on one clock.
"""

from __future__ import annotations

import contextlib
import io
import itertools
import math
import os
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from .._io import atomic_write, atomic_write_text
from .._quiet import quiet
from .._repr import compact_repr
from ..exceptions import BipedError, ModelError, ParameterError
from ..robot.terrain import Flat, Ledge, Profile, Slope, Terrain
from ..robot.urdf import mesh_files
from ..robot.writers import COLORS

if TYPE_CHECKING:
    from ..robot.model import PlanarBiped
    from ..walking.running import RunResult
    from ..walking.simulation import WalkResult

__all__ = [
    "DEFAULT_FPS",
    "ReplayFrames",
    "animate_run",
    "animate_walk",
    "close_visualizer",
    "create_visualizer",
    "export_pose_html",
    "export_run_html",
    "export_side_by_side_html",
    "export_walk_html",
    "replay_frames",
    "run_replay_frames",
    "save_screenshot",
    "show_configuration",
    "view_walk",
]

DEFAULT_FPS = 30  # frames per second of the replay
SCENE_NODE = "walk"  # meshcat node holding robot, ground and footprints
ROOT_NODE = f"{SCENE_NODE}/biped"  # meshcat node of the robot
_GROUND_SIZE = (40.0, 2.0, 0.02)  # m: ground slab (x, y, thickness)
_GROUND_COLOR = 0xB8B8B0
_BACKGROUND = (0.97, 0.97, 0.97)  # RGB in [0, 1]
_FOOTPRINT_SIZE = (0.12, 0.06, 0.004)  # m
# Camera: a side view from -y. Meshcat's camera looks at the world origin, so the scene is shifted
# to put the middle of the walk, at this height, there [m].
_VIEW_HEIGHT = 0.6
_CAMERA_MIN_DISTANCE = 2.5
_VIEW_WIDTH_PER_DISTANCE = 2.4  # visible width / distance of meshcat's default camera


class VisualizationError(BipedError):
    """The viewer could not be built or the HTML could not be written."""


@dataclass(frozen=True)
class ReplayFrames:
    """A walk resampled for display.

    Attributes:
        t: frame times [s]: a uniform grid at ``fps`` over the whole walk (the walk's own time,
            so that a replay played at speed 1 takes as long as the walk), with every step's end
            (each touchdown, and the instant of a failure) inserted as a frame of its own.
        configurations: Pinocchio configurations of the floating model, one per frame (the
            physical pose: the first physical leg always in the first leg's joints, the base
            placed so that the stance foot is where it stands on the ground).
        first_leg_stance: True where the physical leg that started as stance leg is the stance leg.
        footprints: ``(x, leg)`` of every stance-foot position, leg 0 or 1 [m].
        fps: frames per second of the uniform grid.
        terrain: the ground the walk was on (drawn: a slab, tilted for a slope, one per level).
        step: index of the walk's step each frame shows (a touchdown frame ends its step).
        step_ends: time at which each step of the walk ends [s].
        domain: a run's domain each frame shows, 0 stance, 1 flight (a lift-off frame ends its
            stance, a touchdown frame its flight); empty for a walk.
        domain_ends: time at which each of a run's domains ends [s], in time order: a stance's,
            a flight's, ... (empty for a walk).
    """

    t: np.ndarray
    configurations: np.ndarray
    first_leg_stance: np.ndarray
    footprints: list[tuple[float, int]]
    fps: int
    step: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    step_ends: np.ndarray = field(default_factory=lambda: np.zeros(0))
    terrain: Terrain = field(default_factory=Flat)
    domain: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    domain_ends: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __repr__(self) -> str:
        return compact_repr(self)


# Two frame times closer than this are one frame [s] (a touchdown on a grid point).
_SAME_FRAME_S = 1e-9


def replay_frames(biped: PlanarBiped, walk: WalkResult, fps: int = DEFAULT_FPS) -> ReplayFrames:
    """Resample ``walk`` at ``fps`` and express each frame as the physical pose.

    The frames lie on one uniform grid over the walk's time plus the end of every step, so the
    replay keeps the walk's timing (no frames lost at each step's end) and shows each touchdown.
    """
    if isinstance(fps, bool) or not isinstance(fps, int) or fps < 1:
        raise ParameterError(f"fps must be a positive integer, got {fps!r}")
    if not walk.steps:
        raise ParameterError("the walk has no steps to replay")
    if walk.options.record != "full":
        raise ParameterError(
            f"the walk was recorded with record={walk.options.record!r}, which keeps no "
            "trajectory to replay: simulate it with record='full'"
        )
    n = biped.nq
    starts = np.array([float(step.t[0]) for step in walk.steps])
    ends = np.array([float(step.t[-1]) for step in walk.steps])
    count = int(np.floor((ends[-1] - starts[0]) * fps + _SAME_FRAME_S)) + 1
    grid = starts[0] + np.arange(count) / fps
    times = np.union1d(grid, ends)
    times = times[np.concatenate([[True], np.diff(times) > _SAME_FRAME_S])]
    # A frame belongs to the first step whose end it does not pass: a touchdown frame shows the
    # pose at the touchdown, which is the same physical pose before and after the impact.
    which = np.minimum(np.searchsorted(ends + _SAME_FRAME_S, times), len(walk.steps) - 1)
    configs, parity = [], []
    for t, k in zip(times, which, strict=True):
        step = walk.steps[k]
        leg = step.index % 2  # 0: the first stance leg is on the ground
        tk = min(max(t, step.t[0]), step.t[-1])
        q = np.array([np.interp(tk, step.t, step.x[:, i]) for i in range(n)])
        # On the other leg's steps the model's first-leg slots hold the other physical leg:
        # show the mirrored joint values, rooted at the same stance foot.
        configs.append(
            biped.floating_configuration(
                q, foot_at=(step.stance_foot_x, step.stance_foot_z), mirrored=leg == 1
            )
        )
        parity.append(leg == 0)
    footprints = [(float(step.stance_foot_x), step.index % 2) for step in walk.steps]
    last = walk.steps[-1]
    if last.x_plus is not None:  # the final touchdown: the new stance foot's print
        footprints.append((float(last.stance_foot_x + last.step_length), (last.index + 1) % 2))
    return ReplayFrames(
        t=times,
        configurations=np.array(configs),
        first_leg_stance=np.array(parity),
        footprints=footprints,
        fps=fps,
        terrain=walk.options.terrain,
        step=np.array([walk.steps[k].index for k in which], dtype=int),
        step_ends=ends,
    )


def _frame_times(start: float, ends: np.ndarray, fps: int) -> np.ndarray:
    """A uniform grid at ``fps`` from ``start`` to the last of ``ends``, with every end in it."""
    count = int(np.floor((ends[-1] - start) * fps + _SAME_FRAME_S)) + 1
    times = np.union1d(start + np.arange(count) / fps, ends)
    return times[np.concatenate([[True], np.diff(times) > _SAME_FRAME_S])]


def run_replay_frames(biped: PlanarBiped, run: RunResult, fps: int = DEFAULT_FPS) -> ReplayFrames:
    """Resample a run at ``fps`` and express each frame as the physical pose.

    The frames lie on one uniform grid over the run's time plus every lift-off and touchdown
    (and the last sample of a run that failed). Each frame interpolates linearly, inside one
    step's one domain, the configuration q and the world position of the step's first-leg foot
    (:class:`~biped_pin.walking.running.RunSamples`), and places the floating model from that
    foot (:meth:`~biped_pin.robot.model.PlanarBiped.floating_configuration`, mirrored on the
    odd steps): in stance the foot is where it stands, in flight where it flies. A lift-off
    frame shows the end of the stance, a touchdown frame the end of the flight (the impact
    changes no position). The samples between the integrator's steps are straight lines: for a
    smooth replay simulate with ``sample_step`` at most ``1 / fps``.

    Args:
        biped: the robot that ran.
        run: the run, recorded (``record=True``).
        fps: frames per second of the uniform grid.

    Returns:
        The :class:`ReplayFrames`, with the run's domains.

    Raises:
        ParameterError: for a robot that is not a PlanarBiped, a run that is not a RunResult or
            has no samples, or an fps that is not a positive integer.
        StateError: for samples of another robot (q of another length).
    """
    from ..robot.model import PlanarBiped
    from ..walking.running import RunResult

    if isinstance(fps, bool) or not isinstance(fps, int) or fps < 1:
        raise ParameterError(f"fps must be a positive integer, got {fps!r}")
    if not isinstance(biped, PlanarBiped):
        raise ParameterError(f"biped must be a PlanarBiped, got {type(biped).__name__}")
    if not isinstance(run, RunResult):
        raise ParameterError(f"run must be a RunResult, got {type(run).__name__}")
    samples = run.samples
    if samples is None:
        raise ParameterError(
            "the run was simulated with record=False, which keeps no trajectory to replay: "
            "simulate it with record=True"
        )
    if len(samples.t) == 0:
        raise ParameterError("the run has no samples to replay")
    segments = samples.segments()
    seg_ends = np.array([samples.t[b - 1] for _, b, _, _ in segments])
    times = _frame_times(float(samples.t[0]), seg_ends, fps)
    # A frame belongs to the first stretch whose end it does not pass.
    which = np.minimum(np.searchsorted(seg_ends + _SAME_FRAME_S, times), len(segments) - 1)
    configs, parity, steps, domains = [], [], [], []
    for t, k in zip(times, which, strict=True):
        a, b, step, domain = segments[k]
        ts = samples.t[a:b]
        tk = min(max(t, ts[0]), ts[-1])
        q = np.array([np.interp(tk, ts, col) for col in samples.q[a:b].T])
        foot = [float(np.interp(tk, ts, col)) for col in samples.stance_foot[a:b].T]
        mirrored = bool(samples.mirrored[a])
        configs.append(biped.floating_configuration(q, foot_at=foot, mirrored=mirrored))
        parity.append(not mirrored)
        steps.append(step)
        domains.append(domain)
    footprints = [
        (float(samples.stance_foot[a, 0]), step % 2)
        for a, _, step, domain in segments
        if domain == 0
    ]
    last_step = int(samples.step[-1])
    if last_step < len(run.steps) and samples.domain[-1] == 1:  # the final touchdown's print
        footprints.append((float(samples.swing_foot[-1, 0]), (last_step + 1) % 2))
    step_ends = np.array(
        [
            seg_ends[i]
            for i in range(len(segments))
            if i + 1 == len(segments) or segments[i + 1][2] != segments[i][2]
        ]
    )
    return ReplayFrames(
        t=times,
        configurations=np.array(configs),
        first_leg_stance=np.array(parity),
        footprints=footprints,
        fps=fps,
        step=np.array(steps, dtype=int),
        step_ends=step_ends,
        domain=np.array(domains, dtype=int),
        domain_ends=seg_ends,
    )


def _color(rgba: tuple[float, ...]) -> int:
    r, g, b = (round(255 * c) for c in rgba[:3])
    return (r << 16) + (g << 8) + b


_SERVER_START_TIMEOUT = 30.0  # s for the meshcat server to report its addresses


def start_server() -> tuple[subprocess.Popen, str, str]:
    """Start a meshcat server on 127.0.0.1 that ends with this process.

    Returns:
        ``(process, zmq_url, web_url)``.

    Raises:
        VisualizationError: when the server does not start.
    """
    proc = subprocess.Popen(
        [sys.executable, "-u", "-m", "biped_pin.views._meshcat_server"],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        stdin=subprocess.DEVNULL,
    )
    urls: dict[str, str] = {}
    deadline = time.monotonic() + _SERVER_START_TIMEOUT
    while len(urls) < 2:
        line = proc.stdout.readline().decode("utf-8", "replace").strip()
        if not line and (proc.poll() is not None or time.monotonic() > deadline):
            _stop(proc)
            raise VisualizationError("the meshcat server did not start")
        key, sep, value = line.partition("=")
        if sep and key in ("zmq_url", "web_url"):
            urls[key] = value
    return proc, urls["zmq_url"], urls["web_url"]


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:  # still alive: do not leave it behind
            proc.kill()
            proc.wait(timeout=5)
    with contextlib.suppress(Exception):
        proc.stdout.close()


def create_visualizer(
    biped: PlanarBiped, viewer=None, zmq_url: str | None = None, open_browser: bool = False
):
    """A Pinocchio MeshcatVisualizer with the URDF's visual geometry loaded.

    Args:
        biped: the robot (its URDF gives the geometry and colours).
        viewer: an existing ``meshcat.Visualizer``; ``None`` starts a local meshcat server
            that listens on 127.0.0.1 only and ends with this process (:func:`start_server`),
            unless ``zmq_url`` names one.
        zmq_url: address of a running meshcat server.
        open_browser: open the viewer's page in a browser.

    Raises:
        VisualizationError: when the geometry cannot be built or meshcat cannot start.
    """
    import meshcat
    from pinocchio.visualize import MeshcatVisualizer

    folder = Path(biped.source).parent if Path(str(biped.source)).is_file() else None
    try:  # every mesh inside the URDF's folder, before Pinocchio reads (and meshcat embeds) it
        mesh_files(biped.urdf_xml, folder, str(biped.source))
    except ModelError as exc:
        raise VisualizationError(str(exc)) from exc
    try:
        with quiet():  # urdfdom's warnings go to the process's stderr
            visual_model = pin.buildGeomFromUrdfString(
                biped.model, biped.urdf_xml, pin.GeometryType.VISUAL
            )
    except Exception as exc:  # Pinocchio/coal raise RuntimeError with C++ text
        raise VisualizationError(
            f"cannot build the visual geometry of {biped.source}: {exc}"
        ) from exc
    viz = MeshcatVisualizer(biped.model, pin.GeometryModel(), visual_model)
    proc = None
    try:
        if viewer is None:
            if zmq_url is None:
                proc, zmq_url, _ = start_server()
            # meshcat prints its URL when it connects; keep stdout clean for the CLI.
            with contextlib.redirect_stdout(io.StringIO()):
                viewer = meshcat.Visualizer(zmq_url=zmq_url)
        viz.initViewer(viewer=viewer, open=open_browser)
        viz.loadViewerModel(rootNodeName=ROOT_NODE)
    except Exception as exc:  # zmq and meshcat raise many types
        if proc is not None:
            _stop(proc)
        if isinstance(exc, VisualizationError):
            raise
        raise VisualizationError(f"cannot start the meshcat viewer: {exc}") from exc
    viz.biped_pin_server = proc  # close_visualizer stops it
    return viz


def close_visualizer(viz) -> None:
    """Stop the meshcat server that :func:`create_visualizer` started, if any."""
    window = getattr(viz.viewer, "window", None)
    with contextlib.suppress(Exception):
        window.zmq_socket.close(linger=0)
    for proc in (getattr(viz, "biped_pin_server", None), getattr(window, "server_proc", None)):
        if proc is not None:
            _stop(proc)


def _scene(viz, biped: PlanarBiped, frames: ReplayFrames) -> None:
    """Ground, footprints and camera."""
    import meshcat.geometry as mg
    import meshcat.transformations as tf

    v = viz.viewer
    scene = v[SCENE_NODE]
    length, width, thickness = _GROUND_SIZE
    x_lo = min(x for x, _ in frames.footprints)
    x_hi = max(x for x, _ in frames.footprints)
    x_mid = 0.5 * (x_lo + x_hi)
    ground = mg.MeshLambertMaterial(color=_GROUND_COLOR)
    terrain = frames.terrain
    if isinstance(terrain, Slope):  # one slab along the slope, its top through the feet
        a = terrain.angle
        pose = tf.rotation_matrix(-a, [0.0, 1.0, 0.0])
        pose[:3, 3] = [x_mid + thickness / 2 * math.sin(a), 0.0, terrain.height(x_mid)]
        pose[:3, 3] -= thickness / 2 * np.array([0.0, 0.0, math.cos(a)])
        scene["ground"].set_object(mg.Box([length, width, thickness]), ground)
        scene["ground"].set_transform(pose)
    elif isinstance(terrain, (Ledge, Profile)):  # a slab per level, down to the lowest
        edges, levels = terrain.pieces()
        lo_x, hi_x = x_mid - length / 2, x_mid + length / 2
        bounds = (min(lo_x, edges[0] - 1.0), *edges, max(hi_x, edges[-1] + 1.0))
        bottom = min(levels) - thickness
        for i, level in enumerate(levels):
            a_x, b_x = bounds[i], bounds[i + 1]
            node = scene[f"ground/{i}"]
            node.set_object(mg.Box([b_x - a_x, width, level - bottom]), ground)
            node.set_transform(tf.translation_matrix([(a_x + b_x) / 2, 0.0, (level + bottom) / 2]))
    else:
        scene["ground"].set_object(mg.Box([length, width, thickness]), ground)
        scene["ground"].set_transform(tf.translation_matrix([x_mid, 0.0, -thickness / 2]))
    legs = (COLORS["stance_leg"], COLORS["swing_leg"])  # first stance leg, other leg
    for i, (x, leg) in enumerate(frames.footprints):
        node = scene[f"footprints/{i}"]
        node.set_object(
            mg.Box(list(_FOOTPRINT_SIZE)), mg.MeshLambertMaterial(color=_color(legs[leg]))
        )
        z = terrain.height(x)
        node.set_transform(tf.translation_matrix([x, 0.0, z + _FOOTPRINT_SIZE[2] / 2]))
    scene.set_transform(tf.translation_matrix([-x_mid, 0.0, -_VIEW_HEIGHT]))
    distance = max(_CAMERA_MIN_DISTANCE, (x_hi - x_lo + 1.5) / _VIEW_WIDTH_PER_DISTANCE)
    # The camera's position is in three.js's y-up frame: (x, z, -y) of the world.
    v["/Cameras/default/rotated/<object>"].set_property("position", [0.0, 0.0, distance])
    # A plain light background keeps the robot's colours unambiguous (and picture-friendly).
    v["/Background"].set_property("top_color", list(_BACKGROUND))
    v["/Background"].set_property("bottom_color", list(_BACKGROUND))
    v["/Grid"].set_property("visible", False)
    v["/Axes"].set_property("visible", False)


def _placements(viz, configuration: np.ndarray) -> list[tuple[str, np.ndarray]]:
    pin.forwardKinematics(viz.model, viz.data, configuration)
    pin.updateGeometryPlacements(viz.model, viz.data, viz.visual_model, viz.visual_data)
    out = []
    for obj in viz.visual_model.geometryObjects:
        gid = viz.visual_model.getGeometryId(obj.name)
        T = viz.visual_data.oMg[gid].homogeneous
        out.append((viz.getViewerNodeName(obj, pin.GeometryType.VISUAL), T))
    return out


def show_configuration(viz, biped: PlanarBiped, q: object, foot_at=(0.0, 0.0)) -> None:
    """Show any loaded robot in one posture ``q`` (model coordinates [rad]) in the viewer.

    Args:
        viz: a visualizer from :func:`create_visualizer` for ``biped``.
        biped: the robot.
        q: the configuration, in the model's coordinates.
        foot_at: world position ``[x, z]`` of the stance foot [m].
    """
    for name, T in _placements(viz, biped.floating_configuration(q, foot_at)):
        viz.viewer[name].set_transform(T)


def animate_walk(
    viz, biped: PlanarBiped, walk: WalkResult, fps: int = DEFAULT_FPS, repetitions: int = 1
):
    """Set the walk as the viewer's animation (meshcat's time slider plays it).

    Returns:
        The :class:`ReplayFrames` shown.
    """
    frames = replay_frames(biped, walk, fps)
    _animate(viz, biped, frames, repetitions)
    return frames


def animate_run(
    viz, biped: PlanarBiped, run: RunResult, fps: int = DEFAULT_FPS, repetitions: int = 1
):
    """Set a run as the viewer's animation (:func:`run_replay_frames`; meshcat's time slider
    plays it).

    Returns:
        The :class:`ReplayFrames` shown.
    """
    frames = run_replay_frames(biped, run, fps)
    _animate(viz, biped, frames, repetitions)
    return frames


def _animate(viz, biped: PlanarBiped, frames: ReplayFrames, repetitions: int) -> None:
    """The scene, the frames as meshcat's clip (on the motion's clock) and the first pose."""
    import meshcat.animation as ma

    fps = frames.fps
    _scene(viz, biped, frames)
    anim = ma.Animation(default_framerate=fps)
    for t, configuration in zip(frames.t, frames.configurations, strict=True):
        # meshcat's clip time is frame / fps: a (fractional) frame number on the walk's clock.
        with anim.at_frame(viz.viewer, float((t - frames.t[0]) * fps)) as frame:
            for name, T in _placements(viz, configuration):
                frame[name].set_transform(T)
    # The first frame also as the static pose (what a paused page shows).
    for name, T in _placements(viz, frames.configurations[0]):
        viz.viewer[name].set_transform(T)
    viz.viewer.set_animation(anim, play=True, repetitions=repetitions)


@contextlib.contextmanager
def _deterministic_ids():
    """meshcat names its geometry and materials by time-based UUIDs (``uuid.uuid1``); number them
    instead while a page is built, so that an export is reproducible byte for byte."""
    import uuid

    import meshcat.geometry

    counter = itertools.count(1)

    class _Numbered:
        def __getattr__(self, name):
            return getattr(uuid, name)

        @staticmethod
        def uuid1(*args, **kwargs):
            return uuid.UUID(int=next(counter))

    original = meshcat.geometry.uuid
    meshcat.geometry.uuid = _Numbered()
    try:
        yield
    finally:
        meshcat.geometry.uuid = original


# The replay page's heads-up display and controls, added to meshcat's static page. meshcat's own
# animator rewinds to the first frame when a clip ends and hides play/loop in its menu; this
# script shows the walk's clock, step and status over the scene, gives play/pause, restart, loop
# and speed buttons, and holds the last frame (a fall stays on screen, the display turns red).
_HUD_STYLE = """
#biped-pin-hud {position: fixed; left: 12px; bottom: 12px; z-index: 10; padding: 8px 12px;
  font: 14px/1.5 system-ui, sans-serif; color: #222; background: rgba(255, 255, 255, 0.88);
  border: 2px solid #888; border-radius: 6px; min-width: 22em; max-width: 40em}
#biped-pin-hud.completed {border-color: #2a8a2a}
#biped-pin-hud.failed {border-color: #c0392b; background: rgba(255, 225, 220, 0.95)}
#biped-pin-hud .title {font-weight: 600}
#biped-pin-hud .status {font-weight: 600}
#biped-pin-hud.failed .status {color: #c0392b}
#biped-pin-hud button, #biped-pin-hud select {font: inherit; margin-right: 4px}
"""
_HUD_SCRIPT = """
(function () {
  const data = JSON.parse(document.getElementById("biped-pin-walk").textContent);
  const hud = document.getElementById("biped-pin-hud");
  const clock = hud.querySelector(".clock"), step = hud.querySelector(".step");
  const status = hud.querySelector(".status"), loop = hud.querySelector(".loop");
  const speed = hud.querySelector(".speed"), play = hud.querySelector(".play");
  const domain = hud.querySelector(".domain");
  const a = viewer.animator;
  const at = () => a.actions.reduce((m, x) => Math.max(m, x.time), 0);
  const finished = () => a.actions.length > 0 && a.actions.every((x) => x.paused);
  // meshcat's update, except that a finished clip loops or stays on its last frame.
  a.update = function () {
    if (!this.playing) return;
    this.mixer.timeScale = Number(speed.value);
    this.mixer.update(this.clock.getDelta());
    this.viewer.set_dirty();
    if (finished()) {
      if (loop.checked) { this.reset(); this.play(); } else { this.pause(); }
    }
    this.display_progress(at());
  };
  play.onclick = () => {
    if (a.playing) { a.pause(); return; }
    if (finished() || at() >= a.duration) a.reset();
    a.play();
  };
  hud.querySelector(".restart").onclick = () => { a.reset(); a.play(); };
  function draw() {
    const t = at();
    const k = data.ends.findIndex((end) => t <= end + 1e-9);
    const index = k < 0 ? data.ends.length - 1 : k;
    clock.textContent = "t = " + t.toFixed(2) + " s of " + data.duration.toFixed(2) + " s";
    // 0-based, as the walk's messages count steps
    step.textContent = "step " + index + " (" + data.ends.length + " in all)";
    const over = t >= data.duration - 1e-6;
    if (data.domains) {  // a run: the domain shown, stance or flight
      const j = data.domains.findIndex((d) => t <= d[0] + 1e-9);
      domain.textContent = data.domains[j < 0 ? data.domains.length - 1 : j][1];
      hud.dataset.domain = domain.textContent;
    }
    status.textContent = over ? data.outcome : data.motion || "walking";
    hud.className = over ? (data.completed ? "completed" : "failed") : "";
    play.textContent = a.playing ? "pause" : "play";
    requestAnimationFrame(draw);
  }
  draw();
})();
"""


# Play/pause, restart, loop and speed: a replay's controls (its script finds them by class).
_CONTROLS = (
    '<button class="play">pause</button><button class="restart">restart</button>'
    '<label><input type="checkbox" class="loop"> loop</label> '
    '<label>speed <select class="speed"><option value="0.25">0.25&times;</option>'
    '<option value="0.5">0.5&times;</option><option value="1" selected>1&times;</option>'
    '<option value="2">2&times;</option></select></label>'
)


def _hud(biped: PlanarBiped, walk: WalkResult | RunResult, frames: ReplayFrames) -> str:
    """The HTML of the replay's heads-up display, its data and its script (a run's also shows
    the domain, stance or flight)."""
    import html
    import json

    t0 = float(frames.t[0])
    data = {
        "ends": [float(end - t0) for end in frames.step_ends],
        "duration": float(frames.t[-1] - t0),
        "completed": walk.completed,
        "outcome": walk.message if not walk.completed else f"completed: {walk.message}",
    }
    run = len(frames.domain_ends) > 0
    if run:
        names = ("stance", "flight")
        data["motion"] = "running"
        # Every step is a stance, then a flight: the domains alternate from a stance.
        data["domains"] = [
            [float(end - t0), names[i % 2]] for i, end in enumerate(frames.domain_ends)
        ]
    blob = json.dumps(data).replace("</", "<\\/")  # nothing in it may close the script element
    name = html.escape(_robot_label(biped))
    domain = ' &middot; <span class="domain"></span>' if run else ""
    return (
        f"<style>{_HUD_STYLE}</style>"
        '<div id="biped-pin-hud">'
        f'<div class="title">{name}</div>'
        f'<div><span class="clock"></span> &middot; <span class="step"></span>{domain}</div>'
        '<div class="status"></div>'
        f"<div>{_CONTROLS}</div>"
        "</div>"
        f'<script type="application/json" id="biped-pin-walk">{blob}</script>'
        f"<script>{_HUD_SCRIPT}</script>"
    )


def _robot_label(biped: PlanarBiped) -> str:
    return f"biped-pin: {biped.model.name or 'robot'}"


def _decorate(page: str, title: str, body: str = "") -> str:
    """meshcat's static page with our title and extra body content (after meshcat's scripts)."""
    import html

    page = page.replace("<title>MeshCat</title>", f"<title>{html.escape(title)}</title>", 1)
    cut = page.rfind("</body>")
    if cut < 0:
        raise VisualizationError("meshcat's page has no </body>: this meshcat is not supported")
    return page[:cut] + body + page[cut:]


def _export_html(
    biped: PlanarBiped, path: str | os.PathLike, build, what: str, title: str, body=None
) -> Path:
    """Start a private meshcat server, ``build(viz)`` the scene, save its static page atomically.

    ``body(result)``, given the value ``build`` returned, gives HTML added to the page.
    """
    dest = Path(path)
    if not dest.parent.is_dir():
        why = "is a file, not a folder" if dest.parent.exists() else "does not exist"
        raise VisualizationError(f"cannot write {dest}: folder {dest.parent} {why}")
    with _deterministic_ids():  # one numbering for the page: the same walk, the same bytes
        viz = create_visualizer(biped)
        try:
            built = build(viz)
            page = viz.viewer.static_html()
        except Exception as exc:
            raise VisualizationError(f"meshcat could not export the {what}: {exc}") from exc
        finally:
            close_visualizer(viz)
    page = _decorate(page, title, body(built) if body is not None else "")
    return atomic_write_text(dest, page, VisualizationError, f"the HTML {what}")


def export_walk_html(
    biped: PlanarBiped, walk: WalkResult, path: str | os.PathLike, fps: int = DEFAULT_FPS
) -> Path:
    """Write the walk as a self-contained HTML animation (plays from ``file://``).

    Starts a private meshcat server on the loopback interface, builds the scene and animation,
    and saves meshcat's static page atomically. The page plays the walk on its own clock (1 s of
    walk in 1 s, each touchdown a frame), with a heads-up display over the scene: the time, the
    step, and at the end how the walk ended (red for a fall), and play/pause, restart, loop and
    speed controls; the last frame stays on screen when the replay ends.

    Raises:
        VisualizationError: when meshcat fails or the file cannot be written.
    """
    n = len(walk.steps)
    title = f"{_robot_label(biped)} walk, {n} step{'s' if n != 1 else ''}, {walk.status.value}"
    return _export_html(
        biped,
        path,
        lambda viz: animate_walk(viz, biped, walk, fps),
        "animation",
        title,
        lambda frames: _hud(biped, walk, frames),
    )


def export_run_html(
    biped: PlanarBiped, run: RunResult, path: str | os.PathLike, fps: int = DEFAULT_FPS
) -> Path:
    """Write a run as a self-contained HTML animation (plays from ``file://``).

    As :func:`export_walk_html`, from :func:`run_replay_frames`: in stance the stance foot is
    pinned to the ground, in flight the robot flies, placed from its first-leg foot's world
    position. The heads-up display shows the time, the step, the domain (stance or flight)
    and at the end how the run ended.

    Args:
        biped: the robot that ran.
        run: the run (:func:`~biped_pin.walking.running.simulate_running` with
            ``record=True``).
        path: the HTML file to write (atomically).
        fps: frames per second of the replay (each lift-off and touchdown is a frame too).

    Returns:
        The path written.

    Raises:
        ParameterError: for a robot that is not a PlanarBiped, a run that is not a RunResult or
            has no samples, or a bad fps.
        VisualizationError: when meshcat fails or the file cannot be written.
    """
    frames = run_replay_frames(biped, run, fps)  # the arguments checked before any server
    n = len(run.steps)
    title = f"{_robot_label(biped)} run, {n} step{'s' if n != 1 else ''}, {run.status}"

    def build(viz) -> ReplayFrames:
        _animate(viz, biped, frames, 1)
        return frames

    return _export_html(
        biped,
        path,
        build,
        "animation",
        title,
        lambda frames: _hud(biped, run, frames),
    )


def export_pose_html(
    biped: PlanarBiped, q: object, path: str | os.PathLike, foot_at=(0.0, 0.0)
) -> Path:
    """Write one posture of any loaded robot as a self-contained HTML page (meshcat).

    A quick look at a new robot: does its URDF load with the legs, feet and torso where the
    description says?

    Args:
        biped: the robot.
        q: the configuration in the model's coordinates [rad].
        path: the HTML file to write (atomically).
        foot_at: world position ``[x, z]`` of the stance foot [m].

    Raises:
        VisualizationError: when meshcat fails or the file cannot be written.
    """
    configuration = biped.floating_configuration(q, foot_at)  # validates q before any server
    frames = ReplayFrames(
        t=np.zeros(1),
        configurations=configuration[None, :],
        first_leg_stance=np.array([True]),
        footprints=[(float(np.asarray(foot_at, dtype=float)[0]), 0)],
        fps=DEFAULT_FPS,
    )

    def build(viz) -> None:
        _scene(viz, biped, frames)
        for name, T in _placements(viz, configuration):
            viz.viewer[name].set_transform(T)

    return _export_html(biped, path, build, "pose", f"{_robot_label(biped)} pose")


# The side-by-side page. Every replay keeps meshcat's own scene, but the page, not each scene's
# animator, owns the clock: one requestAnimationFrame loop advances one time and seeks every
# scene to it (a scene whose walk is over holds its last frame), so the panes cannot drift apart.
# meshcat's camera framing assumes a view at least this wide for its height [-]
# (_VIEW_WIDTH_PER_DISTANCE), so each scene keeps this aspect ratio or a wider one.
_PANE_ASPECT = (16, 9)
# Below this window width per pane [px] the panes stack (each scene still full width).
_MIN_PANE_WIDTH_PX = 360
# Height kept for the controls bar, a pane's label and its clock line under the scene [em].
_PANE_CHROME_EM = 9
# meshcat's static page: its viewer script, then a script that makes the viewer and feeds it the
# scene's commands (fetches of data: URLs, each handing its bytes to `viewer`).
_MESHCAT_VIEWER = 'var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));'
_COMMAND = 'fetch("data:'  # how each of the scene's commands starts
_SCRIPT_OPEN, _SCRIPT_CLOSE = "<script>", "</script>"
_WALK_DATA_OPEN = '<script type="application/json" id="biped-pin-walk">'
_SIDE_STYLE = """
html, body {margin: 0; height: 100%}
body {display: flex; flex-direction: column; overflow: hidden; color: #222;
  font: 14px/1.5 system-ui, sans-serif; background: #f7f7f7}
#biped-pin-controls {flex: none; padding: 6px 10px; border-bottom: 1px solid #ccc}
#biped-pin-controls .title {font-weight: 600; margin-right: 1em}
#biped-pin-controls button, #biped-pin-controls select {font: inherit; margin-right: 4px}
#biped-pin-panes {flex: 1 1 auto; display: flex; min-height: 0}
#biped-pin-panes .pane {flex: 1 1 0; min-width: 0; padding: 4px 6px; box-sizing: border-box}
.pane .label {font-weight: 600; white-space: nowrap; overflow: hidden; text-overflow: ellipsis}
.pane .label a {font-weight: normal; margin-left: 0.5em}
.pane .scene-box {position: relative; width: 100%; aspect-ratio: $aspect;
  max-height: calc(100vh - ${chrome}em); overflow: hidden; background: #f7f7f7}
.pane .scene {position: absolute; left: 0; top: 0; right: 0; bottom: 0}
.biped-pin-pane-hud {padding: 2px 8px; border-left: 4px solid #888}
.biped-pin-pane-hud.completed {border-color: #2a8a2a}
.biped-pin-pane-hud.failed {border-color: #c0392b; background: rgba(255, 225, 220, 0.95)}
.biped-pin-pane-hud .status {font-weight: 600}
.biped-pin-pane-hud.failed .status {color: #c0392b}
@media (max-width: ${stack}px) {
  body {overflow: auto; height: auto}
  #biped-pin-panes {flex-direction: column}
  .pane .scene-box {max-height: none}
}
"""
_SIDE_SCRIPT = """
(function () {
  const walks = JSON.parse(document.getElementById("biped-pin-walks").textContent);
  const bar = document.getElementById("biped-pin-controls");
  const play = bar.querySelector(".play"), loop = bar.querySelector(".loop");
  const speed = bar.querySelector(".speed");
  const panes = [...document.querySelectorAll("#biped-pin-panes .pane")];
  // The page's one clock [s]; it starts when every scene has its clip.
  const clock = {t: 0, playing: true, started: false, last: 0};
  const end = Math.max(...walks.map((w) => w.duration));
  // Registered before the viewers' own loops: each frame seeks every scene, then they render.
  requestAnimationFrame(tick);
  const viewers = panes.map((pane) => {
    const scene = pane.querySelector(".scene");
    const v = new MeshCat.Viewer(scene);
    // meshcat sizes its canvas to the window's height; here it fills its pane's scene.
    const fit = v.set_3d_pane_size.bind(v);
    v.set_3d_pane_size = (w, h) => fit(w === undefined ? scene.clientWidth : w,
                                       h === undefined ? scene.clientHeight : h);
    v.animator.update = function () {};  // the page's clock moves the clip, not meshcat's
    // Count the scene's commands as they arrive: the clock starts once every object is in.
    const handle = v.handle_command_bytearray.bind(v);
    v.bipedPinHandled = 0;
    v.handle_command_bytearray = (bytes) => { handle(bytes); v.bipedPinHandled += 1; };
    // meshcat's play/pause/time controls would move one pane only.
    v.animator.folder.domElement.parentElement.style.display = "none";
    return v;
  });
  window.bipedPinViewers = viewers;
  window.bipedPinClock = clock;
  const loaded = () => viewers.every(
    (v, i) => (v.animator.duration > 0 || walks[i].duration === 0)  // a one-frame walk
      && v.bipedPinHandled >= Number(panes[i].dataset.commands));
  function tick(now) {
    requestAnimationFrame(tick);
    if (!clock.started) {
      if (!loaded()) return;
      clock.started = true;
      viewers.forEach((v) => v.animator.actions.forEach((action) => action.play()));
    } else if (clock.playing) {
      clock.t += (now - clock.last) / 1000 * Number(speed.value);
      if (clock.t >= end) {
        if (loop.checked && end > 0) { clock.t -= end * Math.floor(clock.t / end); }
        else { clock.t = end; clock.playing = false; }
      }
    }
    clock.last = now;
    viewers.forEach((v, i) => v.animator.seek(Math.min(clock.t, walks[i].duration)));
    panes.forEach((pane, i) => draw(pane, walks[i]));
    play.textContent = clock.playing ? "pause" : "play";
  }
  function draw(pane, data) {
    const hud = pane.querySelector(".biped-pin-pane-hud");
    const t = Math.min(clock.t, data.duration);
    const k = data.ends.findIndex((e) => t <= e + 1e-9);
    const index = k < 0 ? data.ends.length - 1 : k;
    hud.querySelector(".clock").textContent = "t = " + clock.t.toFixed(2) + " s";
    hud.querySelector(".length").textContent = "walk " + data.duration.toFixed(2) + " s";
    // 0-based, as the walk's messages count steps
    hud.querySelector(".step").textContent = "step " + index + " (" + data.ends.length + " in all)";
    const over = clock.t >= data.duration - 1e-6;
    hud.querySelector(".status").textContent = over ? data.outcome : "walking";
    const outcome = data.completed ? " completed" : " failed";
    hud.className = "biped-pin-pane-hud" + (over ? outcome : "");
  }
  play.onclick = () => {
    if (clock.playing) { clock.playing = false; return; }
    if (clock.t >= end) clock.t = 0;
    clock.playing = true;
  };
  bar.querySelector(".restart").onclick = () => { clock.t = 0; clock.playing = true; };
})();
"""


@dataclass(frozen=True)
class _ReplayParts:
    """What a side-by-side page takes from one replay page of :func:`export_walk_html`."""

    viewer_js: str  # meshcat's viewer script
    commands: str  # the script that feeds the scene to `viewer`
    walk: dict  # the HUD's data: step ends, duration, outcome


def _between(text: str, start: int, close: str) -> tuple[str, int]:
    """The text from ``start`` to the next ``close``, and where that is (``("", -1)``: none)."""
    end = text.find(close, start)
    return (text[start:end], end) if end >= 0 else ("", -1)


def _replay_parts(page: str, source: str) -> _ReplayParts:
    """Split a replay page of :func:`export_walk_html` into meshcat's script, the scene and the
    walk's data.

    Raises:
        VisualizationError: when ``page`` is not such a page.
    """
    import json

    where = page.find(_MESHCAT_VIEWER)
    js_end = page.rfind(_SCRIPT_CLOSE, 0, max(where, 0))
    js_start = page.rfind(_SCRIPT_OPEN, 0, max(js_end, 0))
    commands, commands_end = _between(page, where + len(_MESHCAT_VIEWER), _SCRIPT_CLOSE)
    data_at = page.find(_WALK_DATA_OPEN)
    blob, blob_end = _between(page, data_at + len(_WALK_DATA_OPEN), _SCRIPT_CLOSE)
    if min(where, js_end, js_start, commands_end, data_at, blob_end) < 0:
        raise VisualizationError(f"{source} is not a walk replay written by export_walk_html")
    try:
        walk = json.loads(blob)
    except ValueError as exc:
        raise VisualizationError(f"{source}: the walk's data does not parse: {exc}") from exc
    return _ReplayParts(page[js_start + len(_SCRIPT_OPEN) : js_end], commands, walk)


def export_side_by_side_html(
    replays: Sequence[tuple[str, str | os.PathLike]], path: str | os.PathLike, title: str
) -> Path:
    """Write one page that plays replays from :func:`export_walk_html` side by side, on one clock.

    Each pane shows one replay's scene (its label above, a link to the replay's own page, and
    under the scene the time, the step and at the end how that walk ended). One clock drives
    every scene: a single ``requestAnimationFrame`` loop of the page advances one time and seeks
    each scene to it, so the panes show the same instant at every frame, through pause, play,
    restart, loop and speed (one set of controls for all). A walk shorter than the longest holds
    its last frame until the clock ends. Panes share the window's width equally (two panes: each
    half of it) and stack only in a narrow window. The page is self-contained (meshcat's viewer
    inline once, every scene inline) and plays from ``file://``; the same replays give the same
    bytes.

    Args:
        replays: ``(label, replay page)`` per pane, left to right.
        path: the HTML file to write (atomically).
        title: the page's title, also shown in its controls bar.

    Returns:
        The path written.

    Raises:
        ParameterError: when ``replays`` is empty.
        VisualizationError: when a replay cannot be read or is not a page of
            :func:`export_walk_html`, or the file cannot be written.
    """
    import html
    import json
    import string

    if len(replays) == 0:
        raise ParameterError("export_side_by_side_html needs at least one replay")
    dest = Path(path)
    if not dest.parent.is_dir():
        why = "is a file, not a folder" if dest.parent.exists() else "does not exist"
        raise VisualizationError(f"cannot write {dest}: folder {dest.parent} {why}")
    parts, links = [], []
    for _, page_path in replays:
        source = Path(page_path)
        try:
            text = source.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise VisualizationError(f"cannot read the replay {source}: {exc}") from exc
        parts.append(_replay_parts(text, str(source)))
        try:
            links.append(Path(os.path.relpath(source.resolve(), dest.resolve().parent)).as_posix())
        except ValueError:  # another drive (Windows): no relative path, link it absolutely
            links.append(source.resolve().as_uri())
    if any(p.viewer_js != parts[0].viewer_js for p in parts):
        raise VisualizationError("the replays were written by different meshcat versions")
    style = string.Template(_SIDE_STYLE).substitute(
        aspect=f"{_PANE_ASPECT[0]} / {_PANE_ASPECT[1]}",
        chrome=_PANE_CHROME_EM,
        stack=len(replays) * _MIN_PANE_WIDTH_PX - 1,
    )
    panes = "".join(
        f'<div class="pane" data-commands="{p.commands.count(_COMMAND)}">'
        f'<div class="label">{html.escape(label)}'
        f'<a href="{html.escape(link)}">{html.escape(link)}</a></div>'
        '<div class="scene-box"><div class="scene"></div></div>'
        '<div class="biped-pin-pane-hud"><span class="clock"></span> &middot; '
        '<span class="length"></span> &middot; <span class="step"></span>'
        '<div class="status"></div></div></div>'
        for (label, _), link, p in zip(replays, links, parts, strict=True)
    )
    blob = json.dumps([p.walk for p in parts]).replace("</", "<\\/")
    # Each scene's commands see their own viewer as `viewer` (they resolve after the page loads).
    scenes = "".join(
        f"<script>(function () {{ const viewer = window.bipedPinViewers[{i}];"
        f"{p.commands}}})();</script>"
        for i, p in enumerate(parts)
    )
    page = (
        '<!DOCTYPE html>\n<html><head><meta charset="utf-8">'
        f"<title>{html.escape(title)}</title><style>{style}</style></head><body>"
        f'<div id="biped-pin-controls"><span class="title">{html.escape(title)}</span>'
        f"{_CONTROLS}</div>"
        f'<div id="biped-pin-panes">{panes}</div>'
        f"<script>{parts[0].viewer_js}</script>"
        f'<script type="application/json" id="biped-pin-walks">{blob}</script>'
        f"<script>{_SIDE_SCRIPT}</script>{scenes}</body></html>\n"
    )
    return atomic_write_text(dest, page, VisualizationError, "the side-by-side page")


#: Chromium flags for a headless screenshot on a machine without a GPU or a network.
_CHROMIUM_ARGS = (
    "--headless=new",
    "--no-sandbox",
    "--use-angle=swiftshader",  # software WebGL
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",
    "--no-first-run",
)


def save_screenshot(
    page: str | os.PathLike,
    png: str | os.PathLike,
    size: tuple[int, int] = (1200, 500),
    delay: float = 1.0,
) -> Path:
    """Screenshot an exported page (for READMEs and reports); needs Chromium and playwright.

    Args:
        page: an HTML file from :func:`export_walk_html` or :func:`export_pose_html`.
        png: the PNG file to write.
        size: viewport ``(width, height)`` [px].
        delay: seconds to wait after the page has drawn (an animation plays meanwhile) [s].

    Raises:
        VisualizationError: when Chromium or the playwright package is missing, or the page
            does not draw.
    """
    import shutil

    chromium = shutil.which("chromium")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError as exc:
        raise VisualizationError("screenshots need the playwright package") from exc
    if chromium is None:
        raise VisualizationError("screenshots need Chromium (Debian: apt-get install chromium)")
    dest = Path(png)
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=chromium, args=list(_CHROMIUM_ARGS))
            try:
                view = browser.new_page(viewport={"width": size[0], "height": size[1]})
                view.goto(Path(page).resolve().as_uri())
                view.wait_for_selector("canvas")
                time.sleep(delay)
                data = view.screenshot()
            finally:
                browser.close()
    except Exception as exc:  # playwright raises its own error types
        raise VisualizationError(f"the screenshot of {page} failed: {exc}") from exc
    return atomic_write(dest, lambda tmp: Path(tmp).write_bytes(data), VisualizationError, "PNG")


def view_walk(
    biped: PlanarBiped, walk: WalkResult, fps: int = DEFAULT_FPS, open_browser: bool = True
):
    """Play the walk in a live meshcat viewer; returns the visualizer (its ``viewer.url()``)."""
    viz = create_visualizer(biped, open_browser=open_browser)
    try:
        animate_walk(viz, biped, walk, fps)
    except BaseException:
        close_visualizer(viz)
        raise
    return viz
