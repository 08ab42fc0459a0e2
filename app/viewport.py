"""The 3D viewport: one pyvista plotter, three linked subplots (the paper's Figure 9).

Pane 0 shows the standard (source) character playing the clip, pane 1 the
target with the joint angles copied (``core.retarget.direct``) and pane 2 the
target after retargeting.  Two-pane mode hides the direct copy.  Motion is
computed once per clip with vectorised forward kinematics; a frame change only
moves actors.  The plotter is one render window with three renderers, drawn by
VTK into a native window (:mod:`app.native_view`); renders are coalesced (at most
one per ``MIN_RENDER_MS``, or per the last render's duration when that is longer),
except while playing: one render per timeline tick.  A clip's root motion
(``Clip.root``) moves the characters when :attr:`Viewport.root_motion` is on.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import pyvista as pv
from PySide6.QtCore import QTimer, Signal
from PySide6.QtWidgets import QVBoxLayout, QWidget

from core.model.character import HEAD_POINTS, POINT_INDEX, POINT_NAMES
from core.model.kinematics import Pose, forward
from core.model.skeleton import N_DOF
from core.model.root import apply_root, root_transform

from .character_actor import CharacterActor
from .native_view import make_interactor
from .pane_title import BAND_PX, PaneTitle, least_half_height

ROLES = ("source", "direct", "retargeted")
SHIRTS = {"source": (0.35, 0.45, 0.65), "direct": (0.72, 0.45, 0.30), "retargeted": (0.30, 0.58, 0.40)}
BACKGROUND = (0.93, 0.94, 0.96)
RELATIVE = {"direct": "source"}   # pair labels of the direct copy give the offset from the source
MIN_RENDER_MS = 15.0
CLIP_PAD = 0.6        # m around the sensitive points that the camera's clipping range keeps

#: camera presets relative to the shoulder midpoint (metres): view direction (from the
#: focal point towards the camera), focal point, and the half width and half height of
#: the region that must fit in a pane (the distance follows from the pane's aspect)
CAMERAS = {
    "front": ((0.0, 0.0, 1.0), (0.0, -0.2, 0.1), 0.45, 0.58),
    "side": ((1.0, 0.0, 0.0), (0.0, -0.2, 0.1), 0.45, 0.58),
    "signer": ((0.0, 0.2, 1.0), (0.0, -0.04, 0.15), 0.40, 0.47),
    "three_quarter": ((-0.5, 0.15, 1.0), (0.0, -0.2, 0.1), 0.45, 0.58),
}
#: framings that follow the characters: the faces, the hands, the active key pair
FOLLOW = {"face": ((0.0, 0.1, 1.0), 0.11), "hands": ((-0.5, 0.15, 1.0), 0.12),
          "contact": ((-0.5, 0.3, 1.0), 0.13)}
FRAME_MARGIN = 1.25   # the framed region's radius is multiplied by this
SMOOTH = 0.35         # playing: share of the way to the new framing per frame
SMOOTH_GAP_S = 0.15   # frames closer together than this, and
SMOOTH_MAX_STEP = 3   # at most this many frames apart, are "playing"
WHEEL_ZOOM = 1.15     # zoom per wheel step
HEAD_IDX = np.array([POINT_INDEX[n] for n in HEAD_POINTS])
HAND_IDX = {s: np.array([i for i, n in enumerate(POINT_NAMES)
                         if n.startswith(s + "_") and n not in HEAD_POINTS and "styloid" not in n])
            for s in "lr"}
SIGNING_SPACE_Y = -0.42   # m below the shoulders: a hand lower than this hangs, it does not sign
DEFAULT_CAMERA = "three_quarter"  # from the signer's right front: depth of hand-head contacts shows
VIEW_ANGLE = 30.0  # degrees, vertical


def _signing(points: np.ndarray) -> bool:
    """Whether a hand of ``points`` (drawn coordinates) is in the signing space."""
    return any(points[idx][:, 1].mean() > SIGNING_SPACE_Y for idx in HAND_IDX.values())


def signing_hands(points: np.ndarray) -> np.ndarray:
    """The hand points (drawn coordinates, metres) of the hands in the signing space --
    above :data:`SIGNING_SPACE_Y` -- or of both hands when neither is."""
    hands = [points[idx] for idx in HAND_IDX.values()]
    up = [h for h in hands if h[:, 1].mean() > SIGNING_SPACE_Y]
    return np.concatenate(up or hands)


def contact_view(pairs) -> tuple:
    """A view direction for the key pairs: from the front-right for the right hand on the
    head, front-left for the left, from the front, a little above, for the hands."""
    keys = [(p, q) for kind, p, q, _ in pairs if kind == "key"]
    if not keys or any(p.startswith("r_") and q.startswith("l_") for p, q in keys) \
            or any(p.startswith("l_") and q.startswith("r_") for p, q in keys):
        return (0.0, 0.35, 1.0) if keys else FOLLOW["contact"][0]
    return (0.5, 0.3, 1.0) if keys[0][0].startswith("l_") else (-0.5, 0.3, 1.0)


def with_root(pose: Pose, root, pelvis) -> Pose:
    """``pose`` (pelvis fixed at ``pelvis`` (3,), world metres) moved by the root motion
    ``root`` ((N, 6), see :mod:`core.model.root`; ``None``: unchanged)."""
    if root is None:
        return pose
    n = pose.positions.shape[0]
    root = root[:n] if root.shape[0] >= n else np.concatenate([root, np.repeat(root[-1:], n - root.shape[0], 0)])
    R, _ = root_transform(root, n)
    return Pose(np.einsum("nab,njbc->njac", R, pose.rotations),
                apply_root(root, pose.positions, pelvis), apply_root(root, pose.points, pelvis))


@dataclass(frozen=True)
class Motion:
    """A pane's motion with its poses computed -- by :func:`motion`, which may run off the
    GUI thread -- for :meth:`Viewport.set_motion`: the ``character``, the root motion
    ``root`` ((N, 6) or None), the pose with the pelvis fixed (``fixed``) and moved by the
    root motion (``rooted``; None without root motion)."""

    character: object
    root: np.ndarray | None
    fixed: Pose
    rooted: Pose | None


def motion(character, dof: np.ndarray, root: np.ndarray | None = None) -> Motion:
    """The poses of ``dof`` (N, 70) radians on ``character``, with and without the root
    motion ``root`` ((N, 6) or None): the forward kinematics of a whole clip, which takes
    seconds for tens of thousands of frames (thread-safe, Qt-free)."""
    root = None if root is None else np.asarray(root, float)
    fixed = forward(character, dof)
    rooted = None if root is None else with_root(fixed, root, character.offsets[0])
    return Motion(character, root, fixed, rooted)


def zoom_toward(renderer, x: int, y: int, factor: float) -> None:
    """Dolly the camera of ``renderer`` by ``factor`` toward the point under display
    pixel ``(x, y)`` (on the focal plane): that point stays under the cursor."""
    cam = renderer.GetActiveCamera()
    focal = np.asarray(cam.GetFocalPoint())
    renderer.SetWorldPoint(*focal, 1.0)
    renderer.WorldToDisplay()
    z = renderer.GetDisplayPoint()[2]
    renderer.SetDisplayPoint(float(x), float(y), z)
    renderer.DisplayToWorld()
    w = np.asarray(renderer.GetWorldPoint())
    target = w[:3] / w[3] if abs(w[3]) > 1e-12 else focal
    shift = (target - focal) * (1.0 - 1.0 / factor)
    cam.SetFocalPoint(*(focal + shift))
    cam.SetPosition(*(np.asarray(cam.GetPosition()) + shift))
    cam.Dolly(factor)


def one_clear(render_window, panes, background):
    """Clear the whole window once per frame instead of once per pane: a renderer over the
    whole window, drawn first, with nothing in it but the panes' ``background`` (colour and
    depth cleared), and the panes' own clearing off.  In llvmpipe a clear of part of the
    window (a pane's, scissored) is drawn pixel by pixel, a clear of all of it is not: three
    pane clears cost about 4.5 ms of CPU a frame in a 1182x589 viewport, one whole clear
    next to nothing.  The panes do not overlap, so the picture is the same.  Returns the
    background renderer (not interactive: mouse events still find the panes)."""
    from vtkmodules.vtkRenderingCore import vtkRenderer
    bg = vtkRenderer()
    bg.SetViewport(0.0, 0.0, 1.0, 1.0)
    bg.SetBackground(*background)
    bg.SetInteractive(False)
    panes = list(panes)
    for r in panes:                 # the collection renders in order: the background first
        render_window.RemoveRenderer(r)
    render_window.AddRenderer(bg)
    for r in panes:
        render_window.AddRenderer(r)
        r.SetErase(False)
    return bg


class Viewport(QWidget):
    """Three (or two) linked panes of characters; ``set_frame`` moves them all."""

    rendered = Signal()
    followChanged = Signal(str)     # the following view ("face", "hands", "contact") or ""

    def __init__(self, parent=None):
        super().__init__(parent)
        # 8x MSAA (pyvista's default) and the five-light kit triple the cost of a frame in
        # software OpenGL; one headlight is VTK's cheapest lighting (a second light cost
        # about 20 % of a frame in llvmpipe and looked much the same)
        self.plotter = make_interactor(self, shape=(1, 3), border=True, border_color="white",
                                       border_width=3, multi_samples=1, lighting="none")
        lay = QVBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.addWidget(self.plotter)
        self.titles = []
        for col in range(3):
            self.plotter.subplot(0, col)
            self.plotter.set_background(BACKGROUND)
            self.plotter.add_light(pv.Light(light_type="headlight", intensity=0.95), only_active=True)
            self.titles.append(PaneTitle(self.plotter.renderer, (0.1, 0.1, 0.15)))
        self.plotter.link_views()
        self._background = one_clear(self.plotter.render_window, self.plotter.renderers, BACKGROUND)
        self.actors: dict[str, CharacterActor | None] = dict.fromkeys(ROLES)
        self.poses: dict = dict.fromkeys(ROLES)       # as drawn (with root motion when shown)
        self._placed: dict = dict.fromkeys(ROLES)     # (pose, frame) each actor shows now
        self._fixed: dict = dict.fromkeys(ROLES)      # pelvis fixed (forward kinematics)
        self.roots: dict = dict.fromkeys(ROLES)       # root motion (N, 6) of each pane, or None
        self._rooted: dict = dict.fromkeys(ROLES)     # _fixed moved by the root (None: not yet)
        self.root_motion = True             # show root motion (View > Root motion)
        self._camera_shift = np.zeros(3)    # root translation the preset camera follows now
        self.frame = 0
        self.two_panes = False
        self.markers_visible = False
        self._last_render = 0.0
        self._render_cost_ms = 0.0
        self.closed = False     # close_plotter ran: nothing may reach VTK any more
        self._timer = QTimer(self)
        self._timer.setSingleShot(True)
        self._timer.timeout.connect(self.render_now)
        self._holding = False
        self.camera_preset = DEFAULT_CAMERA
        self.follow: str | None = None      # None, "face", "hands" or "contact"
        self._playing = False               # while the timeline plays: set_frame renders at once
        self.follow_zoom = 1.0
        self._last_frame_t = 0.0
        self.set_camera(DEFAULT_CAMERA)
        style = self.plotter.iren.interactor.GetInteractorStyle()
        style.AddObserver("MouseWheelForwardEvent", lambda *_: self.wheel_zoom(WHEEL_ZOOM))
        style.AddObserver("MouseWheelBackwardEvent", lambda *_: self.wheel_zoom(1.0 / WHEEL_ZOOM))

    # ---- content --------------------------------------------------------------
    def set_character(self, role: str, character) -> None:
        """Draw ``character`` in the pane of ``role`` (replacing what was there)."""
        col = ROLES.index(role)
        old = self.actors[role]
        if old is not None:
            old.remove()
        self.actors[role] = CharacterActor(self.plotter, character, col, SHIRTS[role])
        self.actors[role].set_markers_visible(self.markers_visible)
        self.actors[role].set_detailed(not self._playing)
        self._placed[role] = None
        self.set_motion(role, None)

    def set_motion(self, role: str, dof: np.ndarray | None, root: np.ndarray | None = None,
                   poses: Motion | None = None) -> None:
        """Motion of the pane: DOF (N, 70) radians, or ``None`` for the rest pose, and its
        root motion ``root`` ((N, 6), :mod:`core.model.root`; ``None``: the pelvis
        stays put), shown while :attr:`root_motion` is on.  ``poses``: the same motion
        with its poses already computed (:func:`motion`, in a worker), used when it is
        of the pane's character; then ``dof`` and ``root`` are not read."""
        actor = self.actors[role]
        if actor is None:
            return
        if poses is not None and poses.character is actor.character:
            fixed, root, rooted = poses.fixed, poses.root, poses.rooted
        else:
            fixed, rooted = forward(actor.character, np.zeros((1, N_DOF)) if dof is None else dof), None
        self._fixed[role], self._rooted[role] = fixed, rooted
        self.roots[role] = None if root is None else np.asarray(root, float)
        self._apply_root(role)
        if role == "source":
            self._follow_root()
        self._place(role)
        self.request_render()

    def _apply_root(self, role: str) -> None:
        fixed, root = self._fixed[role], self.roots[role]
        shown = self.root_motion and root is not None and fixed is not None
        if shown and self._rooted[role] is None:
            self._rooted[role] = with_root(fixed, root, self.actors[role].character.offsets[0])
        self.poses[role] = self._rooted[role] if shown else fixed

    def set_root_motion(self, on: bool) -> None:
        """Show the clips' root motion (the character walks and turns) or pin the pelvis."""
        self.root_motion = bool(on)
        for role in ROLES:
            if self.actors[role] is not None and self._fixed[role] is not None:
                self._apply_root(role)
                self._place(role)
        self._follow_root()
        self.request_render()

    def has_root_motion(self) -> bool:
        return any(r is not None for r in self.roots.values())

    def _follow_root(self) -> None:
        """Keep a preset camera on the standard character as its root motion carries it
        (the following views follow the drawn points anyway)."""
        root = self.roots["source"] if self.root_motion else None
        k = min(max(self.frame, 0), root.shape[0] - 1) if root is not None else 0
        shift = root[k, :3] if root is not None else np.zeros(3)
        if self.follow is None:
            cam = self.plotter.renderers[0].camera
            delta = shift - self._camera_shift
            cam.focal_point = tuple(np.asarray(cam.focal_point) + delta)
            cam.position = tuple(np.asarray(cam.position) + delta)
        self._camera_shift = shift

    def show_pose(self, role: str, dof) -> None:
        """Show one pose (DOF (70,) radians) in a pane without replacing its motion."""
        actor = self.actors[role]
        if actor is None:
            return
        p = forward(actor.character, np.asarray(dof, float)[None])
        actor.set_pose(p.rotations[0], p.positions[0], p.points[0])
        self._placed[role] = None
        self.request_render()

    def set_title(self, role: str, text: str) -> None:
        """The title at the top of the pane of ``role`` (handed to VTK only when it
        changes: VTK renders new text then)."""
        title = self.titles[ROLES.index(role)]
        if self.closed:             # fitting measures the text in the render window: gone
            title.text = text
        elif title.text != text:
            title.set(text)
            self.request_render()

    def title(self, role: str) -> str:
        """The title of the pane of ``role`` (whole, as set)."""
        return self.titles[ROLES.index(role)].text

    def set_pairs(self, role: str, pairs) -> None:
        """Highlighted pairs of a pane; see :meth:`CharacterActor.set_pairs`."""
        if self.actors[role] is not None:
            self.actors[role].set_pairs(pairs)
            self.request_render()

    def n_frames(self) -> int:
        return max((p.points.shape[0] for p in self.poses.values() if p is not None), default=1)

    def set_frame(self, i: int, pairs=None) -> None:
        """Show frame ``i`` in every pane (a shorter motion holds its last frame); ``pairs``
        (see :meth:`CharacterActor.set_pairs`), when given, are highlighted in every pane."""
        step = abs(int(i) - self.frame)
        self.frame = int(i)
        moved = {role: self._place(role, pairs) for role in ROLES}
        for role, ref in RELATIVE.items():      # labels relative to a pane that moved alone
            if moved[ref] and not moved[role] and self.actors[role] is not None:
                self.actors[role].set_pairs(self.actors[role].pairs)
        if self.roots["source"] is not None:
            self._follow_root()
        now = time.perf_counter()
        if self.follow is not None:   # playing (the next frame, soon): glide; a jump: snap
            self._follow(smooth=step <= SMOOTH_MAX_STEP and now - self._last_frame_t < SMOOTH_GAP_S)
        self._last_frame_t = now
        if self.playing:
            self.render_now()         # one frame drawn per timeline tick
        else:
            self.request_render()

    def _place(self, role, pairs=None) -> bool:
        """Pose the actor of ``role`` at the current frame (with ``pairs``, when given);
        an actor already showing that frame of that motion is left as it is (no vertex
        update, nothing for VTK to upload).  True when it moved."""
        actor, pose = self.actors[role], self.poses[role]
        if actor is None or pose is None:
            return False
        actor.reference = self.actors[RELATIVE[role]] if role in RELATIVE else None
        k = min(max(self.frame, 0), pose.points.shape[0] - 1)
        placed = self._placed[role]
        if placed is not None and placed[0] is pose and placed[1] == k:
            if pairs is not None:
                actor.set_pairs(pairs)
            return False
        actor.set_pose(pose.rotations[k], pose.positions[k], pose.points[k], pairs)
        self._placed[role] = (pose, k)
        return True

    @property
    def playing(self) -> bool:
        """Whether the timeline plays: each frame is then rendered at once, with the
        light bodies (full detail again when it stops)."""
        return self._playing

    @playing.setter
    def playing(self, playing: bool) -> None:
        playing = bool(playing)
        if playing == self._playing:
            return
        self._playing = playing
        for a in self.actors.values():
            if a is not None:
                a.set_detailed(not playing)
        if not playing:
            self.request_render()

    # ---- view options -------------------------------------------------------
    def set_markers_visible(self, visible: bool) -> None:
        self.markers_visible = bool(visible)
        for a in self.actors.values():
            if a is not None:
                a.set_markers_visible(visible)
        self.request_render()

    def set_two_panes(self, two: bool) -> None:
        """Two panes (standard | retargeted) or three (standard | direct | retargeted)."""
        self.two_panes = bool(two)
        r = self.plotter.renderers
        if two:
            r[0].SetViewport(0.0, 0.0, 0.5, 1.0)
            r[1].SetViewport(0.0, 0.0, 0.0, 0.0)
            r[2].SetViewport(0.5, 0.0, 1.0, 1.0)
        else:
            for k in range(3):
                r[k].SetViewport(k / 3, 0.0, (k + 1) / 3, 1.0)
        r[1].SetDraw(not two)
        self._fit()
        for t in self.titles:
            t.fit()
        self.request_render()

    def set_camera(self, preset: str) -> None:
        """Apply a camera preset: ``front``, ``side``, ``signer`` (signer's view, head height)
        or ``three_quarter`` (the default); the following views ``face``, ``hands`` and
        ``contact`` (the active key pair) are set with :meth:`set_follow`."""
        if preset in FOLLOW:
            self.set_follow(preset)
            return
        view, focal, _, _ = CAMERAS[preset]
        self.camera_preset = preset
        self.follow = None
        self.followChanged.emit("")
        cam = self.plotter.renderers[0].camera
        v = np.asarray(view, float) / np.linalg.norm(view)
        focal = np.asarray(focal, float) + self._camera_shift   # on the walking character
        cam.focal_point = tuple(focal)
        cam.position = tuple(focal + v)
        cam.up = (0.0, 1.0, 0.0)
        cam.view_angle = VIEW_ANGLE
        self._fit()
        self.request_render()

    def set_follow(self, mode: str | None) -> None:
        """Frame and follow the faces (``"face"``), the hands (``"hands"``) or the active
        key pair (``"contact"``; the hands when no pair is active) in every pane;
        ``None`` goes back to the last preset."""
        if mode is None:
            self.set_camera(self.camera_preset)
            return
        self.follow = mode
        self.follow_zoom = 1.0
        cam = self.plotter.renderers[0].camera
        src = self.actors["source"]
        v = np.asarray(contact_view(src.pairs) if mode == "contact" and src is not None else FOLLOW[mode][0], float)
        cam.position = tuple(np.asarray(cam.focal_point) + v / np.linalg.norm(v))
        cam.up = (0.0, 1.0, 0.0)
        self._follow(smooth=False)
        self.followChanged.emit(mode)
        self.request_render()

    def followed_points(self) -> np.ndarray:
        """The points the following view frames, in drawn coordinates (k, 3), metres."""
        actors = [self.actors[r] for r in self.visible_roles() if self.actors[r] is not None]
        if self.follow == "contact":
            keys = [a.points[[POINT_INDEX[p], POINT_INDEX[q]]] for a in actors
                    for kind, p, q, _ in a.pairs if kind == "key"]
            if keys:
                return np.concatenate(keys)
        if not actors:
            return np.zeros((1, 3))
        if self.follow == "face":
            return np.concatenate([a.points[HEAD_IDX] for a in actors])
        pts = [signing_hands(a.points) for a in actors]
        if self.follow == "contact" and not any(_signing(a.points) for a in actors):
            # no contact and no hand signing (a BVH file's rest or walk): the heads stay in
            # the picture with the hands, not cut off above a close-up of hanging hands
            pts += [a.points[HEAD_IDX] for a in actors]
        return np.concatenate(pts)

    def visible_roles(self) -> tuple:
        return ("source", "retargeted") if self.two_panes else ROLES

    def _follow(self, smooth: bool) -> None:
        """Aim the camera at the followed points and set its distance so they fit a pane."""
        pts = self.followed_points()
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        centre = 0.5 * (lo + hi)
        radius = max(0.5 * float(np.linalg.norm(hi - lo)) * FRAME_MARGIN, FOLLOW[self.follow][1])
        radius /= self.follow_zoom
        cam = self.plotter.renderers[0].camera
        focal = np.asarray(cam.focal_point)
        v = np.asarray(cam.position) - focal
        dist_now = float(np.linalg.norm(v))
        v /= max(dist_now, 1e-9)
        cols = 2 if self.two_panes else 3
        w, h = max(self.plotter.width() / cols, 1), max(self.plotter.height(), 1)
        half_h = radius * max(1.0, h / w)
        half_h /= 1.0 - 2.0 * BAND_PX / max(h, 4.0 * BAND_PX)    # the region below the titles' band
        # the sphere of ``radius`` fits the narrower of the two view angles
        dist = half_h / np.sin(np.radians(VIEW_ANGLE / 2))
        if smooth:
            centre = focal + SMOOTH * (centre - focal)
            dist = dist_now + SMOOTH * (dist - dist_now)
        cam.focal_point = tuple(centre)
        cam.position = tuple(centre + v * dist)

    def wheel_zoom(self, factor: float) -> None:
        """Zoom by ``factor`` (> 1: closer) toward the point under the mouse cursor; in a
        following view, zoom the framing instead."""
        if self.follow is not None:
            self.follow_zoom *= factor
            self._follow(smooth=False)
            self.request_render()
            return
        iren = self.plotter.iren.interactor
        x, y = iren.GetEventPosition()
        ren = iren.FindPokedRenderer(x, y)
        zoom_toward(ren, x, y, factor)
        self.request_render()

    def _fit(self):
        """Set the camera distance so the preset's region fits one pane."""
        if self.follow is not None:
            self._follow(smooth=False)
            return
        _, _, hw, hh = CAMERAS[self.camera_preset]
        cols = 2 if self.two_panes else 3
        w, h = max(self.plotter.width() / cols, 1), max(self.plotter.height(), 1)
        half_h = max(hh, hw * h / w, least_half_height(hh, h))   # the heads below the titles
        cam = self.plotter.renderers[0].camera
        focal = np.asarray(cam.focal_point)
        v = np.asarray(cam.position) - focal
        v /= max(np.linalg.norm(v), 1e-9)
        cam.position = tuple(focal + v * half_h / np.tan(np.radians(VIEW_ANGLE / 2)))

    def resizeEvent(self, event):
        super().resizeEvent(event)
        if self.closed:
            return
        self._fit()
        for t in self.titles:
            t.fit()
        self.request_render()

    def reset_camera(self) -> None:
        self.set_camera(DEFAULT_CAMERA)

    # ---- rendering ----------------------------------------------------------
    def request_render(self) -> None:
        """Schedule one render; calls are coalesced.

        Renders are at least ``MIN_RENDER_MS`` apart, and at least as far apart as
        the last render took, so a slow (software) OpenGL leaves half the GUI
        thread's time to events.
        """
        if self._timer.isActive():
            return
        gap = max(MIN_RENDER_MS, self._render_cost_ms)
        wait = gap - 1000.0 * (time.perf_counter() - self._last_render)
        self._timer.start(max(0, int(wait)))

    def hold_render(self, ms: int) -> None:
        """Draw what changes now and over the next ``ms`` ms in one render, at most
        ``ms`` ms from now (``render_now`` draws it sooner): an edit and its
        retargeting reach the screen together."""
        if not self._holding:
            self._holding = True
            self._timer.start(int(ms))

    def render_now(self) -> None:
        self._timer.stop()
        self._holding = False
        t0 = time.perf_counter()
        self._clip_range()
        if not self.closed:           # fitting measures text in the render window
            for t in self.titles:
                t.refit()             # the pane may have been resized since the title was fitted
        self.plotter.render()
        self._last_render = time.perf_counter()
        self._render_cost_ms = 1000.0 * (self._last_render - t0)
        self.rendered.emit()

    def _clip_range(self) -> None:
        """Near and far planes of the shared camera around every drawn character: their
        sensitive points padded by :data:`CLIP_PAD` (one cheap call instead of VTK
        measuring every prop of the three renderers)."""
        pts = [a.points for a in self.actors.values() if a is not None]
        if not pts:
            self.plotter.renderers[0].ResetCameraClippingRange()
            return
        pts = np.concatenate(pts)
        lo, hi = pts.min(axis=0) - CLIP_PAD, pts.max(axis=0) + CLIP_PAD
        self.plotter.renderers[0].ResetCameraClippingRange(lo[0], hi[0], lo[1], hi[1], lo[2], hi[2])

    def grab_image(self) -> np.ndarray:
        """The viewport as an RGB image (H, W, 3) uint8, rendered now."""
        self.render_now()
        return self.plotter.screenshot(None, return_img=True)

    def close_plotter(self) -> None:
        """Release the interactor and its render window (call before closing)."""
        self._timer.stop()
        self.closed = True
        for a in self.actors.values():
            if a is not None:
                a.remove()
        self.actors = dict.fromkeys(ROLES)
        self.plotter.close()
