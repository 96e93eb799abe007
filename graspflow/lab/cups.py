"""Dataset 4: multimodal grasps of cup-like objects (the multimodal paper), imaged by ray casting in MuJoCo.

Per sample: a depth image and an object silhouette with contact areas, computed with
``mujoco.mj_multiRay`` from a depth camera and a colour camera (no OpenGL needed); the hand posture as
the 27 lab markers (x, y, z) in the cup frame; the grasp type as a one-hot vector. As in the multimodal paper, the
images are cropped to the object and resized (the ray grid spans the object's projected bounding box),
background pixels are 0, and contact areas are the silhouette pixels where the hand touches the cup.
Cups are solid truncated cones (their opening is not modelled) with an optional handle made of capsules.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from graspflow.lab.anatomy import forward_kinematics, keypoints_openpose21, rotation_matrices, sample_hand
from graspflow.lab.config import CupsLab
from graspflow.lab.grasp_types import APERTURE_UNIT_M, grasp_type, mid_size_m
from graspflow.lab.skin import lab_marker_layout, marker_positions, sample_skin

CUP_GRASPS = ("handle", "above", "side")
# The lab family used for each cup grasp, and which fingertips touch the cup.
_FAMILY = {"handle": "thumb_index", "above": "sphere", "side": "large_diameter"}
_TOUCHING = {"handle": (4, 8), "above": (4, 8, 12, 16), "side": (4, 8, 12, 16, 20)}
_OPPOSED = {"handle": (8,), "above": (8, 12, 16), "side": (8, 12, 16)}  # fingertips facing the thumb
_HANDLE_BAR_M = 0.012
_CONTACT_RADIUS_M = 0.012
_RING = 24


@dataclass(frozen=True)
class Cup:
    name: str
    bottom_radius_m: float
    top_radius_m: float
    height_m: float
    handle: bool
    handle_radius_m: float

    def radius_at(self, z: float) -> float:
        return self.bottom_radius_m + (self.top_radius_m - self.bottom_radius_m) * z / self.height_m

    def handle_arc(self, n: int = 9) -> np.ndarray:
        """Points (n, 3) along the handle's centre line: a half ring on the +x side."""
        angles = np.linspace(-np.pi / 2, np.pi / 2, n)
        centre_z = 0.55 * self.height_m
        x0 = self.radius_at(centre_z) - 0.004
        return np.stack(
            [x0 + self.handle_radius_m * np.cos(angles), np.zeros(n), centre_z + self.handle_radius_m * np.sin(angles)],
            axis=1,
        )

    def mjcf(self) -> str:
        angle = np.linspace(0, 2 * np.pi, _RING, endpoint=False)
        rings = [
            np.c_[r * np.cos(angle), r * np.sin(angle), np.full(_RING, z)]
            for r, z in ((self.bottom_radius_m, 0.0), (self.top_radius_m, self.height_m))
        ]
        vertices = " ".join(f"{v:.6f}" for v in np.concatenate(rings).ravel())
        geoms = ['<geom name="body" type="mesh" mesh="body"/>']
        if self.handle:
            arc = self.handle_arc()
            geoms += [
                f'<geom name="handle{k}" type="capsule" size="0.006" '
                f'fromto="{" ".join(f"{v:.6f}" for v in np.r_[arc[k], arc[k + 1]])}"/>'
                for k in range(len(arc) - 1)
            ]
        return (
            f'<mujoco model="{self.name}"><asset><mesh name="body" vertex="{vertices}"/></asset>'
            f"<worldbody>{''.join(geoms)}</worldbody></mujoco>"
        )

    def bounding_box(self) -> np.ndarray:
        r = max(self.bottom_radius_m, self.top_radius_m)
        x_max = self.handle_arc()[:, 0].max() + 0.006 if self.handle else r
        return np.array([[-r, -r, 0.0], [x_max, r, self.height_m]])


def sample_cups(count: int, rng: np.random.Generator) -> list[Cup]:
    """Cups, mugs and beakers: radius 3-5 cm, height 7-14 cm, up to 35 % wider at the top; two without handle."""
    cups = []
    for k in range(count):
        bottom = rng.uniform(0.030, 0.048)
        cups.append(
            Cup(
                f"cup{k + 1:02d}",
                bottom,
                bottom * rng.uniform(1.0, 1.35),
                rng.uniform(0.07, 0.14),
                handle=k % 8 != 7,
                handle_radius_m=rng.uniform(0.018, 0.03),
            )
        )
    return cups


class _Scene:
    """One cup loaded in MuJoCo, for ray casting."""

    def __init__(self, cup: Cup):
        import mujoco

        self.mujoco = mujoco
        self.model = mujoco.MjModel.from_xml_string(cup.mjcf())
        self.data = mujoco.MjData(self.model)
        mujoco.mj_forward(self.model, self.data)

    def cast(self, origin: np.ndarray, directions: np.ndarray) -> np.ndarray:
        """Distance along each unit direction to the cup (NaN where the ray misses)."""
        n = len(directions)
        geom = np.zeros(n, dtype=np.int32)
        dist = np.zeros(n)
        self.mujoco.mj_multiRay(
            self.model,
            self.data,
            origin.astype(np.float64),
            np.ascontiguousarray(directions, dtype=np.float64).ravel(),
            None,
            True,
            -1,
            geom,
            dist,
            None,
            n,
            5.0,
        )
        return np.where(dist >= 0, dist, np.nan)


def _camera(centre: np.ndarray, distance: float, azimuth: float, elevation: float):
    position = centre + distance * np.array(
        [np.sin(azimuth) * np.cos(elevation), -np.cos(azimuth) * np.cos(elevation), np.sin(elevation)]
    )
    forward = (centre - position) / np.linalg.norm(centre - position)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    return position, forward, right, np.cross(right, forward)


def _image_rays(cup: Cup, camera, shape: tuple[int, int]) -> np.ndarray:
    """Unit ray directions (rows*cols, 3) over the object's projected bounding box, padded by 4 %."""
    position, forward, right, up = camera
    lo, hi = cup.bounding_box()
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    rel = corners - position
    depth = rel @ forward
    u, v = rel @ right / depth, rel @ up / depth
    pad_u, pad_v = 0.04 * np.ptp(u), 0.04 * np.ptp(v)
    rows, cols = shape
    us = np.linspace(u.min() - pad_u, u.max() + pad_u, cols)
    vs = np.linspace(v.max() + pad_v, v.min() - pad_v, rows)  # image rows from top to bottom
    grid_u, grid_v = np.meshgrid(us, vs)
    rays = forward + grid_u[..., None] * right + grid_v[..., None] * up
    return (rays / np.linalg.norm(rays, axis=-1, keepdims=True)).reshape(-1, 3)


def _frame(first: np.ndarray, second: np.ndarray) -> np.ndarray:
    """Orthonormal frame (columns) whose x is ``first`` and whose y is ``second`` made orthogonal to it."""
    x = first / np.linalg.norm(first)
    y = second - (second @ x) * x
    y /= np.linalg.norm(y)
    return np.column_stack([x, y, np.cross(x, y)])


# For each grasp: the world direction of the grasp axis (thumb tip -> opposed fingertips) and of the
# back of the hand, in the cup frame (z up, handle on +x, cameras on -y).
_PLACEMENT = {
    "above": (np.array([0.0, -1.0, 0.0]), np.array([0.0, 0.0, 1.0])),  # thumb behind the rim, fingers in front
    "side": (np.array([0.0, -1.0, 0.0]), np.array([-1.0, 0.0, 0.2])),  # hand on the -x side, thumb behind
    "handle": (np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0])),  # thumb in front of the bar, index behind
}


def _hand_pose(kind: str, cup: Cup, keypoints_palm: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Palm frame in the cup frame: the grasp axis spans the cup (or the handle bar) at its middle."""
    thumb = keypoints_palm[4]
    fingers = keypoints_palm[list(_OPPOSED[kind])].mean(axis=0)
    axis_world, back_world = _PLACEMENT[kind]
    jitter = rotation_matrices(np.array([0.0, 0.0, 1.0]), np.array(np.deg2rad(rng.normal(0, 8))))
    rotation = jitter @ _frame(axis_world, back_world) @ _frame(fingers - thumb, np.array([0.0, 0.0, 1.0])).T
    middle = rotation @ (thumb + fingers) / 2
    target = {
        "above": np.array([0.0, 0.0, cup.height_m - 0.01]),
        "side": np.array([0.0, 0.0, cup.height_m * 0.5]),
        "handle": cup.handle_arc()[4],
    }[kind]
    pose = np.eye(4)
    pose[:3, :3] = rotation
    pose[:3, 3] = target - middle + rng.normal(0.0, 0.003, 3)
    return pose


def _contacts(scene: _Scene, cup: Cup, kind: str, tips: np.ndarray) -> np.ndarray:
    """Points where the touching finger parts meet the cup: rays from each toward the cup."""
    points = []
    for tip in tips:
        if kind == "handle":
            arc = cup.handle_arc()
            goal = arc[np.argmin(np.linalg.norm(arc - tip, axis=1))]
        else:
            goal = np.array([0.0, 0.0, np.clip(tip[2], 0.005, cup.height_m - 0.005)])
        direction = goal - tip
        if np.linalg.norm(direction) < 1e-9:
            continue
        direction /= np.linalg.norm(direction)
        hit = scene.cast(tip, direction[None])[0]
        if np.isfinite(hit) and hit < 0.05:
            points.append(tip + hit * direction)
    return np.array(points).reshape(-1, 3)


def simulate_cups(cfg: CupsLab, rng: np.random.Generator) -> tuple[pd.DataFrame, dict]:
    """All samples as one row each (modalities as flat float32 arrays) and the shapes of the modalities."""
    cups = sample_cups(cfg.objects, rng)
    combos = [(cup, kind) for cup in cups for kind in CUP_GRASPS if kind != "handle" or cup.handle]
    counts = np.full(len(combos), cfg.samples // len(combos))
    counts[rng.choice(len(combos), cfg.samples - counts.sum(), replace=False)] += 1
    test = set(rng.choice([c.name for c in cups], cfg.test_objects, replace=False))
    hands = [sample_hand(f"cup_subject{k + 1}", rng) for k in range(4)]
    rows = []
    scenes = {cup.name: _Scene(cup) for cup in cups}
    for (cup, kind), count in zip(combos, counts, strict=True):
        family = grasp_type(_FAMILY[kind])
        for k in range(int(count)):
            hand = hands[k % len(hands)]
            markers = lab_marker_layout(hand)
            skin = sample_skin(markers, rng, sta_mm=0.0)
            size = {
                "handle": _HANDLE_BAR_M,
                "above": 2 * cup.top_radius_m,
                "side": 2 * cup.radius_at(cup.height_m / 2),
            }[kind]
            coords = np.r_[(size - mid_size_m(family.name)) / APERTURE_UNIT_M, rng.uniform(-1, 1, family.dimension - 1)]
            coords[0] += rng.normal(0.0, 0.1)
            posture = family.posture(coords)
            posture[0, :2] = 0.0
            palm = np.eye(4)[None]
            keypoints = keypoints_openpose21(hand, forward_kinematics(hand, posture, palm))[0]
            pose = _hand_pose(kind, cup, keypoints, rng)
            world = forward_kinematics(hand, posture, pose[None])
            tips = keypoints_openpose21(hand, world)[0][list(_TOUCHING[kind])]
            xyz = marker_positions(hand, markers, skin, world, posture)[0] + rng.normal(0.0, 0.0005, (len(markers), 3))
            contacts = _contacts(scenes[cup.name], cup, kind, tips)
            centre = np.array([0.0, 0.0, cup.height_m / 2])
            azimuth, elevation = np.deg2rad(rng.normal(0, 6)), np.deg2rad(20 + rng.normal(0, 4))
            colour_cam = _camera(centre, 0.55 + rng.normal(0, 0.02), azimuth, elevation)
            depth_cam = _camera(centre, 0.55 + rng.normal(0, 0.02), azimuth + np.deg2rad(4), elevation)
            rays = _image_rays(cup, colour_cam, cfg.silhouette_shape)
            dist = scenes[cup.name].cast(colour_cam[0], rays)
            silhouette = np.isfinite(dist)
            hits = colour_cam[0] + np.nan_to_num(dist)[:, None] * rays
            if len(contacts):
                near = np.min(np.linalg.norm(hits[:, None] - contacts[None], axis=2), axis=1) < _CONTACT_RADIUS_M
            else:
                near = np.zeros(len(rays), dtype=bool)
            depth_rays = _image_rays(cup, depth_cam, cfg.depth_shape)
            depth = scenes[cup.name].cast(depth_cam[0], depth_rays) * (depth_rays @ depth_cam[1])  # along the axis
            rows.append(
                {
                    "object": cup.name,
                    "grasp_type": kind,
                    "sample": k + 1,
                    "split": "test" if cup.name in test else "train",
                    "depth": np.nan_to_num(depth).astype(np.float32),
                    "silhouette": silhouette.astype(np.float32),
                    "contact": (silhouette & near).astype(np.float32),
                    "markers": xyz.ravel().astype(np.float32),
                    "grasp_onehot": np.eye(len(CUP_GRASPS), dtype=np.float32)[CUP_GRASPS.index(kind)],
                    "fingertips": tips.ravel().astype(np.float32),
                    "bottom_radius_m": cup.bottom_radius_m,
                    "top_radius_m": cup.top_radius_m,
                    "height_m": cup.height_m,
                    "has_handle": cup.handle,
                    "aperture_c1": float(coords[0]),
                }
            )
    shapes = {
        "depth": list(cfg.depth_shape),
        "silhouette": list(cfg.silhouette_shape),
        "contact": list(cfg.silhouette_shape),
        "markers": [len(lab_marker_layout(hands[0])), 3],
        "grasp_onehot": [len(CUP_GRASPS)],
        "fingertips": [-1, 3],
        "marker_names": [m.name for m in lab_marker_layout(hands[0])],
        "grasp_types": list(CUP_GRASPS),
    }
    return pd.DataFrame(rows), shapes
