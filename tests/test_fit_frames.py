"""Choosing a calibration's frames: the information of a frame, and the greedy D-optimal design."""

from __future__ import annotations

import numpy as np

from graspflow.fit.config import CalibrationSettings
from graspflow.fit.frame_selection import frame_information, greedy_d_optimal, prior_scale
from graspflow.hand.model import HandModel, human_tree
from graspflow.io.layouts import load_layout


def test_a_frame_s_information_is_the_schur_complement_of_its_posture():
    """A_f^T A_f equals J_g^T J_g - J_g^T J_q (J_q^T J_q)^-1 J_q^T J_g from a finite-difference Jacobian of
    the markers on the globals and the posture together, with a hidden marker's rows left out."""
    layout, _ = load_layout("lab27")
    model = HandModel.create(layout)
    rng = np.random.default_rng(3)
    model.sta[[j is not None for j in layout.sta_joints], 1] = 0.002  # a non-zero skin term
    free = human_tree().free_except(())
    q = np.zeros(len(human_tree()))
    q[free] = rng.uniform(0.1, 0.6, len(free))
    observed = model.points(q)[0].copy()
    observed[5] = np.nan
    scale = prior_scale(model, CalibrationSettings())
    rows = frame_information(model, observed[None], q[None], free, scale, marker_sd=0.001)[0]

    from graspflow.fit.frame_selection import _global_vector, _with_globals

    sta_points = np.array([j is not None for j in layout.sta_joints])
    x0 = _global_vector(model, sta_points)
    seen = np.repeat(np.isfinite(observed).all(axis=1), 3)

    def markers(x, posture):
        return _with_globals(model, x, sta_points).points(posture)[0].ravel()[seen] / 0.001

    def column(shift):
        return (shift(1e-6) - shift(-1e-6)) / 2e-6

    jac_g = np.column_stack(
        [column(lambda h, g=g: markers(x0 + h * scale[g] * np.eye(len(x0))[g], q)) for g in range(len(x0))]
    )
    jac_q = np.column_stack([column(lambda h, j=j: markers(x0, q + h * np.eye(len(q))[j])) for j in free])
    schur = jac_g.T @ jac_g - jac_g.T @ jac_q @ np.linalg.solve(jac_q.T @ jac_q, jac_q.T @ jac_g)
    information = rows.T @ rows
    np.testing.assert_allclose(information, schur, atol=1e-4 * np.abs(schur).max())
    assert np.abs(rows[15:18]).max() == 0.0  # the hidden marker's three rows


def test_the_lazy_greedy_design_picks_what_the_plain_greedy_one_does():
    rng = np.random.default_rng(0)
    rows = rng.normal(size=(40, 4, 9)) * rng.uniform(0.1, 2.0, (40, 1, 1))
    lazy = greedy_d_optimal(rows, 8)
    plain, information = [], np.eye(9)
    for _ in range(8):
        gains = [-np.inf if f in plain else np.linalg.slogdet(information + rows[f].T @ rows[f])[1] for f in range(40)]
        plain.append(int(np.argmax(gains)))
        information += rows[plain[-1]].T @ rows[plain[-1]]
    assert lazy == plain
