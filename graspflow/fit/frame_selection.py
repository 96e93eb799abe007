"""Which frames a subject's calibration is solved on.

Two ways: frames spread over the range of motion (farthest-point sampling of the markers in a palm-fixed
frame), or, among such a spread pool, the frames that tell most about the calibration's unknowns: a
greedy D-optimal design (the observability-index selection of robot calibration, e.g. Sun and Hollerbach
2008) over each frame's Fisher information on the geometry, the marker offsets and the soft-tissue terms,
with the frame's own posture marginalised out.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from graspflow.fit.config import CalibrationSettings
from graspflow.fit.ik import initial_posture
from graspflow.hand import kinematics as kin
from graspflow.hand.model import HandGeometry, HandModel


def usable_frames(model: HandModel, positions: np.ndarray, max_hidden: int) -> np.ndarray:
    """Frames with every rigid palm/forearm marker and all but at most ``max_hidden`` others seen."""
    seen = np.isfinite(positions).all(axis=2)
    rigid = np.array(model.layout.rigid_root)
    return np.flatnonzero(seen[:, rigid].all(axis=1) & ((~seen).sum(axis=1) <= max_hidden))


def select_calibration_frames(
    model: HandModel, positions: np.ndarray, count: int, rng: np.random.Generator, max_hidden: int = 0
) -> np.ndarray:
    """Frames with every rigid palm/forearm marker and all but at most ``max_hidden`` others seen,
    spread over the range of motion by farthest-point sampling of the markers' positions in a
    palm-fixed frame (so that moving the whole arm does not count). Fingertip markers hide most in
    closed hands, so asking for every marker would leave the calibration few flexed postures; a
    hidden marker counts at its mean position in the sampling (the calibration skips it)."""
    usable = usable_frames(model, positions, max_hidden)
    if len(usable) < count:
        raise ValueError(
            f"only {len(usable)} frames see enough markers (at most {max_hidden} hidden); calibration needs {count}"
        )
    rigid = np.array(model.layout.rigid_root)
    candidates = usable[:: max(1, len(usable) // 20000)]
    reference = positions[candidates[0], rigid]
    rotation, translation = kabsch_batch(positions[np.ix_(candidates, rigid)], reference)
    local = np.matmul(positions[candidates], rotation.transpose(0, 2, 1)) + translation[:, None, :]
    local = np.where(np.isfinite(local), local, np.nanmean(local, axis=0)).reshape(len(candidates), -1)
    chosen = [int(rng.integers(len(candidates)))]
    distance = np.linalg.norm(local - local[chosen[0]], axis=1)
    for _ in range(count - 1):
        chosen.append(int(np.argmax(distance)))
        distance = np.minimum(distance, np.linalg.norm(local - local[chosen[-1]], axis=1))
    return np.sort(candidates[chosen])


def kabsch_batch(model_points: np.ndarray, observed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`~graspflow.fit.ik.kabsch` of many point sets (n, k, 3) onto one (k, 3) at once: rotations
    (n, 3, 3) and translations (n, 3)."""
    a0, b0 = model_points.mean(axis=1), observed.mean(axis=0)
    u, _, vt = np.linalg.svd(np.matmul((model_points - a0[:, None]).transpose(0, 2, 1), observed - b0))
    d = np.sign(np.linalg.det(np.matmul(vt.transpose(0, 2, 1), u.transpose(0, 2, 1))))
    flip = np.ones((len(d), 3))
    flip[:, 2] = d
    rotation = np.matmul(vt.transpose(0, 2, 1) * flip[:, None, :], u.transpose(0, 2, 1))
    return rotation, b0 - np.matmul(rotation, a0[:, :, None])[..., 0]


def prior_scale(model: HandModel, settings: CalibrationSettings) -> np.ndarray:
    """The prior sd of each global unknown of the calibration (geometry, marker offsets, the soft-tissue
    terms of the markers near joints), in the order of the frame selection's information."""
    n_sta = sum(j is not None for j in model.layout.sta_joints)
    offset_m = np.asarray(settings.offset_prior_mm, dtype=float) / 1000.0
    return np.r_[
        model.geometry.prior_sd(settings.length_prior),
        np.tile(offset_m, len(model.layout.points)),
        np.full(2 * n_sta, settings.soft_tissue_prior_mm / 1000.0),
    ]


def _global_vector(model: HandModel, sta_points: np.ndarray) -> np.ndarray:
    return np.concatenate([model.geometry.to_vector(), model.offsets.ravel(), model.sta[sta_points][:, [1, 3]].ravel()])


def _with_globals(model: HandModel, x: np.ndarray, sta_points: np.ndarray) -> HandModel:
    n_geo, n_points = len(model.geometry.to_vector()), len(model.layout.points)
    offsets = x[n_geo : n_geo + 3 * n_points].reshape(n_points, 3)
    sta = model.sta.copy()
    sta[np.ix_(sta_points, [1, 3])] = x[n_geo + 3 * n_points :].reshape(-1, 2)
    return HandModel(HandGeometry.from_vector(x[:n_geo]), model.layout, offsets, sta, model.tree)


def frame_information(
    model: HandModel, observed: np.ndarray, postures: np.ndarray, free: np.ndarray, scale: np.ndarray, marker_sd: float
) -> np.ndarray:
    """Per frame, the rows A_f whose Gram matrix A_f^T A_f is the frame's Fisher information on the
    calibration's global unknowns (geometry, offsets, soft tissue; each in units of ``scale``, its prior
    sd) once its own posture is marginalised: the marker Jacobian on the globals projected off the span
    of its Jacobian on the posture. Hidden markers contribute no rows. Returns (n_frames, 3 n_points, n_g)."""
    sta_points = np.array([j is not None for j in model.layout.sta_joints])
    x0 = _global_vector(model, sta_points)
    n_frames, n_points = len(postures), len(model.layout.points)
    seen = np.repeat(np.isfinite(observed).all(axis=2), 3, axis=1)  # (n_frames, 3 n_points)
    jac_global = np.empty((n_frames, 3 * n_points, len(x0)))
    for g in range(len(x0)):  # central differences, each over all frames at once
        step = 1e-4 * scale[g]
        high, low = x0.copy(), x0.copy()
        high[g] += step
        low[g] -= step
        diff = _with_globals(model, high, sta_points).points(postures) - _with_globals(model, low, sta_points).points(
            postures
        )
        jac_global[:, :, g] = diff.reshape(n_frames, -1) / (2 * step) * scale[g]
    arrays = model.arrays()
    rows = np.zeros_like(jac_global)
    for f in range(n_frames):
        _, jac_q = kin.points_and_jacobian(postures[f], *arrays)
        mask = seen[f]
        basis, _ = np.linalg.qr(jac_q[mask][:, free])
        block = jac_global[f][mask]
        rows[f][mask] = block - basis @ (basis.T @ block)
    return rows / marker_sd


def static_posture(model: HandModel, observed: np.ndarray, free: np.ndarray, rest: np.ndarray) -> np.ndarray:
    """One frame's posture by static IK (palm pose by Kabsch, then every free joint)."""
    return initial_posture(model, observed, free, rest)[0]


def select_informative_frames(
    model: HandModel,
    positions: np.ndarray,
    count: int,
    rng: np.random.Generator,
    free: np.ndarray,
    rest: np.ndarray,
    *,
    pool: int,
    scale: np.ndarray,
    marker_sd: float,
    max_hidden: int = 0,
    solve_postures: Callable[[Sequence[tuple]], list] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """``count`` frames chosen greedily, each the one that most raises log det of the information on the
    calibration's unknowns (prior information the identity, in prior-sd units), from a pool of ``pool``
    frames spread over the range of motion; postures by static IK with ``model`` (:func:`static_posture`
    on each ``(model, observed, free, rest)``, by ``solve_postures`` where given: a pool of workers).
    Returns the frames (sorted) and their postures."""
    # the pool is at most the usable frames (too few for ``count``: the spread selection says so)
    usable = len(usable_frames(model, positions, max_hidden))
    candidates = select_calibration_frames(model, positions, max(count, min(pool, usable)), rng, max_hidden)
    jobs = [(model, positions[f], free, rest) for f in candidates]
    postures = np.array(solve_postures(jobs) if solve_postures else [static_posture(*job) for job in jobs])
    rows = frame_information(model, positions[candidates], postures, free, scale, marker_sd)
    chosen = np.sort(greedy_d_optimal(rows, count))
    return candidates[chosen], postures[chosen]


def greedy_d_optimal(rows: np.ndarray, count: int) -> list[int]:
    """Greedily ``count`` of the frames (each its information rows A_f, (n_frames, m, n)), each the one
    that most raises log det(I + sum A_f^T A_f): by the matrix determinant lemma, the one with the largest
    log det(I + A_f C A_f^T), C the current posterior covariance (updated by Woodbury)."""
    covariance = np.eye(rows.shape[2])

    def gain(f: int) -> float:
        a = rows[f]
        return float(np.linalg.slogdet(np.eye(len(a)) + a @ covariance @ a.T)[1])

    # Lazy: information only grows, so a frame's gain only falls as others are chosen. A stale gain is an
    # upper bound, and a fresh gain above every stale one is the best.
    bounds = np.array([gain(f) for f in range(len(rows))])
    fresh = np.ones(len(rows), dtype=bool)
    chosen: list[int] = []
    while len(chosen) < count:
        best = int(np.argmax(bounds))
        if not fresh[best]:
            bounds[best], fresh[best] = gain(best), True
            continue
        a = rows[best]
        inner = np.linalg.inv(np.eye(len(a)) + a @ covariance @ a.T)
        covariance = covariance - covariance @ a.T @ inner @ a @ covariance
        chosen.append(best)
        bounds[best] = -np.inf
        fresh[:] = False
    return chosen


def choose_frames(
    model: HandModel,
    positions: np.ndarray,
    settings: CalibrationSettings,
    rng: np.random.Generator,
    free: np.ndarray,
    rest: np.ndarray,
    solve_postures: Callable[[Sequence[tuple]], list] | None = None,
) -> tuple[np.ndarray, np.ndarray | None]:
    """The calibration frames by ``settings.frame_selection``, and their postures where the selection
    solved them (None: the calibration solves them); ``solve_postures`` as in
    :func:`select_informative_frames`."""
    if settings.frame_selection == "spread":
        return select_calibration_frames(model, positions, settings.frames, rng, settings.max_hidden_markers), None
    return select_informative_frames(
        model,
        positions,
        settings.frames,
        rng,
        free,
        rest,
        pool=settings.candidate_pool,
        scale=prior_scale(model, settings),
        marker_sd=settings.marker_sd_mm / 1000.0,
        max_hidden=settings.max_hidden_markers,
        solve_postures=solve_postures,
    )
