"""Levenberg-Marquardt for least squares with shared unknowns and one block of unknowns per frame.

The calibration has the structure of bundle adjustment: a few hundred shared unknowns (the subject's
geometry, the marker offsets, the soft-tissue terms) and one posture per frame, where each frame's
residuals depend on the shared unknowns and on that frame's posture only. The normal equations are then
block-arrow shaped, and each step is solved exactly by eliminating the frame blocks (the Schur
complement on the shared unknowns; Triggs et al. 2000, "Bundle adjustment - a modern synthesis",
section 6.1), which costs one small dense solve per frame and one dense solve on the shared unknowns.

- Robust loss: soft-L1 on each residual group (a marker's three coordinates together), by iteratively
  reweighted Gauss-Newton, the weights being the loss's slope at the current residuals.
- Priors: quadratic, diagonal, on the shared unknowns and on the blocks.
- Bounds on the block unknowns (joint limits): each step is projected onto the box, and a coordinate that
  sits on a bound with the gradient pushing outward is held for that step (a projected, active-set LM).
- Damping after Nielsen (1999): the gain ratio sets lambda, scaled by the normal matrix's diagonal.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.linalg import cho_factor, cho_solve


@dataclass
class Priors:
    """Quadratic priors: shared unknowns ``(g - mean) / sd``; blocks ``weight * (b - block_mean)``."""

    mean: np.ndarray  # (n_shared,)
    sd: np.ndarray  # (n_shared,)
    block_mean: np.ndarray  # (n_frames, n_block)
    block_weight: np.ndarray  # (n_frames, n_block), zero where a coordinate has no prior


@dataclass
class BlockSolution:
    shared: np.ndarray  # (n_shared,)
    blocks: np.ndarray  # (n_frames, n_block)
    cost: float
    evaluations: int
    converged: bool


# evaluate(shared, blocks, jacobian) -> residuals (n_frames, n_groups, group_size), and with jacobian=True
# also d/d(shared) (n_frames, n_groups, group_size, n_shared) and d/d(block) (..., n_block).
Evaluate = Callable[[np.ndarray, np.ndarray, bool], tuple]


def _soft_l1(squared: np.ndarray, scale: float | None) -> tuple[np.ndarray, np.ndarray]:
    """Per-group loss scale^2 rho(s / scale^2), rho(z) = 2 (sqrt(1 + z) - 1), and its slope rho';
    plain least squares (s, 1) without a scale."""
    if scale is None:
        return squared, np.ones_like(squared)
    root = np.sqrt(1.0 + squared / scale**2)
    return 2.0 * scale**2 * (root - 1.0), 1.0 / root


def _cost(residuals, shared, blocks, priors: Priors, loss_scale: float | None) -> float:
    loss, _ = _soft_l1(np.sum(residuals**2, axis=-1), loss_scale)
    shared_prior = (shared - priors.mean) / priors.sd
    block_prior = priors.block_weight * (blocks - priors.block_mean)
    return 0.5 * float(loss.sum() + shared_prior @ shared_prior + np.sum(block_prior**2))


def solve_blocks(
    evaluate: Evaluate,
    shared: np.ndarray,
    blocks: np.ndarray,
    priors: Priors,
    lower: np.ndarray,
    upper: np.ndarray,
    *,
    loss_scale: float | None,
    max_evaluations: int,
    ftol: float = 1e-6,
    xtol: float = 1e-9,
) -> BlockSolution:
    """Minimise the cost over ``shared`` and ``blocks`` (n_frames, n_block), the blocks within ``lower``
    and ``upper`` (broadcast to the blocks): soft-L1 on each residual group with ``loss_scale`` (in the
    residuals' units; None: plain least squares), plus the priors. Stops when a step lowers the cost by
    less than ``ftol`` of it or moves the unknowns by less than ``xtol`` of their norm, or after
    ``max_evaluations`` evaluations of the residuals."""
    shared = shared.astype(float).copy()
    lower, upper = np.broadcast_to(lower, blocks.shape), np.broadcast_to(upper, blocks.shape)
    blocks = np.clip(blocks.astype(float), lower, upper)
    n_shared = len(shared)
    prior_precision = 1.0 / priors.sd**2
    block_precision = priors.block_weight**2
    residuals, jac_shared, jac_block = evaluate(shared, blocks, True)
    cost = _cost(residuals, shared, blocks, priors, loss_scale)
    evaluations, damping, growth, converged = 1, 1e-3, 2.0, False
    while evaluations < max_evaluations:
        n_frames = len(blocks)
        _, slope = _soft_l1(np.sum(residuals**2, axis=-1), loss_scale)
        w = np.repeat(slope, residuals.shape[-1], axis=1)  # (F, m): each group's weight on its coordinates
        r = residuals.reshape(n_frames, -1)
        js = jac_shared.reshape(n_frames, r.shape[1], n_shared)
        jb = jac_block.reshape(n_frames, r.shape[1], -1)
        wjb = jb * w[..., None]
        # Normal equations: [U W; W' V] with U shared x shared, V block-diagonal, W coupling.
        u, coupling = _shared_normal(jac_shared, jac_block, slope)
        u += np.diag(prior_precision)
        v = np.matmul(wjb.transpose(0, 2, 1), jb) + _diagonal(block_precision)
        grad_shared = (r * w).ravel() @ js.reshape(-1, n_shared) + prior_precision * (shared - priors.mean)
        grad_block = np.matmul(r[:, None, :], wjb)[:, 0] + block_precision * (blocks - priors.block_mean)
        held = ((blocks <= lower) & (grad_block > 0)) | ((blocks >= upper) & (grad_block < 0))
        if max(np.abs(grad_shared).max(), np.abs(np.where(held, 0.0, grad_block)).max(initial=0.0)) < 1e-12:
            converged = True
            break
        while evaluations < max_evaluations:
            step = _damped_step(u, v, coupling, grad_shared, grad_block, held, damping)
            if step is None:  # not positive definite at this damping
                damping, growth = damping * growth, growth * 2.0
                continue
            d_shared, d_block = step
            new_shared = shared + d_shared
            new_blocks = np.clip(blocks + d_block, lower, upper)
            d_block = new_blocks - blocks
            # The Gauss-Newton model's decrease for the step actually taken (after projection).
            jd = js @ d_shared + np.matmul(jb, d_block[:, :, None])[..., 0]
            curvature = (
                np.sum(w * jd**2) + d_shared @ (prior_precision * d_shared) + np.sum(block_precision * d_block**2)
            )
            predicted = -(grad_shared @ d_shared + np.sum(grad_block * d_block) + 0.5 * curvature)
            new_residuals = evaluate(new_shared, new_blocks, False)
            evaluations += 1
            new_cost = _cost(new_residuals, new_shared, new_blocks, priors, loss_scale)
            gain = (cost - new_cost) / predicted if predicted > 0 else -1.0
            if gain > 0:
                small_step = np.sqrt(d_shared @ d_shared + np.sum(d_block**2)) <= xtol * (
                    np.sqrt(shared @ shared + np.sum(blocks**2)) + xtol
                )
                small_decrease = cost - new_cost <= ftol * cost
                shared, blocks, cost = new_shared, new_blocks, new_cost
                damping *= max(1.0 / 3.0, 1.0 - (2.0 * gain - 1.0) ** 3)
                growth = 2.0
                if small_step or small_decrease:
                    converged = True
                else:
                    residuals, jac_shared, jac_block = evaluate(shared, blocks, True)
                break
            # At a minimum the model promises less than rounding can show: as MINPACK's ftol test, both the
            # promised and the actual relative change under ftol end the solve (a rejected step changes nothing).
            if predicted <= ftol * cost and abs(cost - new_cost) <= ftol * cost:
                converged = True
                break
            damping, growth = damping * growth, growth * 2.0
        if converged:
            break
    return BlockSolution(shared, blocks, cost, evaluations, converged)


def _shared_normal(jac_shared: np.ndarray, jac_block: np.ndarray, slope: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """U = sum J_s' w J_s (n_shared, n_shared) and the couplings W_f = J_s,f' w J_b,f (F, n_shared, n_block),
    group by group over the shared unknowns each residual group depends on: a marker sees its own offsets
    and skin terms and the geometry of its own chain, a few tenths of the shared unknowns."""
    n_frames, n_groups, _, n_shared = jac_shared.shape
    u = np.zeros((n_shared, n_shared))
    coupling = np.zeros((n_frames, n_shared, jac_block.shape[-1]))
    used = (jac_shared != 0.0).any(axis=(0, 2))  # (n_groups, n_shared)
    for k in range(n_groups):
        columns = np.flatnonzero(used[k])
        if not len(columns):
            continue
        js = jac_shared[:, k][:, :, columns]  # (F, group_size, c)
        wjs = js * slope[:, k, None, None]
        u[np.ix_(columns, columns)] += wjs.reshape(-1, len(columns)).T @ js.reshape(-1, len(columns))
        coupling[:, columns] += np.matmul(wjs.transpose(0, 2, 1), jac_block[:, k])
    return u, coupling


def _diagonal(values: np.ndarray) -> np.ndarray:
    """Stack of diagonal matrices (F, n, n) from rows of diagonals (F, n)."""
    out = np.zeros(values.shape + values.shape[-1:])
    index = np.arange(values.shape[-1])
    out[:, index, index] = values
    return out


def _damped_step(u, v, coupling, grad_shared, grad_block, held, damping):
    """Solve the damped normal equations by eliminating the blocks; None if not positive definite."""
    n_block = v.shape[-1]
    index = np.arange(n_block)
    # Marquardt's scaling, floored so that a coordinate no residual sees is still damped.
    u_diag = np.diag(u)
    u = u + np.diag(damping * np.maximum(u_diag, 1e-6 * u_diag.max()))
    v = v.copy()
    v_diag = v[:, index, index]
    v[:, index, index] += damping * np.maximum(v_diag, 1e-6 * v_diag.max(axis=1, keepdims=True) + 1e-12)
    # A held coordinate takes no step: its row and column become the identity's.
    grad_block = np.where(held, 0.0, grad_block)
    coupling = np.where(held[:, None, :], 0.0, coupling)
    keep = ~held
    v = v * (keep[:, :, None] & keep[:, None, :])
    v[:, index, index] = np.where(held, 1.0, v[:, index, index])
    try:
        factors = np.linalg.cholesky(v)  # every frame's at once; raises if one is not positive definite
        # With V_f = L_f L_f': Y_f = L_f^-1 W_f' and z_f = L_f^-1 g_f, so that W V^-1 W' = sum Y_f' Y_f
        # (one symmetric product over the stacked Y_f) and W V^-1 g = sum Y_f' z_f. All frames' L_f^-1
        # come from one batched inverse of the small triangular factors.
        inverse = np.linalg.inv(factors)
        y = np.matmul(inverse, coupling.transpose(0, 2, 1))  # (F, n_block, n_shared)
        z = np.matmul(inverse, grad_block[:, :, None])[..., 0]  # (F, n_block)
        stacked = y.reshape(-1, len(u))
        schur = u - stacked.T @ stacked
        reduced = -grad_shared + stacked.T @ z.ravel()
        d_shared = cho_solve(cho_factor(schur, lower=True, check_finite=False), reduced, check_finite=False)
    except np.linalg.LinAlgError:
        return None
    # d_block_f = -V_f^-1 (g_f + W_f' d_shared) = -L_f'^-1 (z_f + Y_f d_shared)
    d_block = -np.matmul(inverse.transpose(0, 2, 1), (z + y @ d_shared)[:, :, None])[..., 0]
    return d_shared, np.where(held, 0.0, d_block)
