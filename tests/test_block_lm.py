"""The block Levenberg-Marquardt solver against SciPy's least_squares on the same problems."""

import numpy as np
import pytest
from scipy.optimize import least_squares

from graspflow.fit.block_lm import Priors, _damped_step, solve_blocks

N_FRAMES, N_GROUPS, GROUP, N_SHARED, N_BLOCK, HIDDEN = 7, 4, 3, 4, 2, 3


def _problem(seed: int, group: int = GROUP, outliers: int = 0, n_groups: int = N_GROUPS):
    """Residual r[f, k, d] = sum_i A[k, d, i] tanh(M[k] g + N[k] b_f)_i - y[f, k, d]: each frame's
    residuals depend on the shared g and on its own block b_f only."""
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(n_groups, group, HIDDEN))
    m = rng.normal(size=(n_groups, HIDDEN, N_SHARED)) * 0.5
    n = rng.normal(size=(n_groups, HIDDEN, N_BLOCK)) * 0.5
    shared_true = rng.normal(size=N_SHARED)
    blocks_true = rng.normal(size=(N_FRAMES, N_BLOCK))

    def model(shared, blocks):
        z = np.einsum("kis,s->ki", m, shared)[None] + np.einsum("kib,fb->fki", n, blocks)
        return z, np.einsum("kdi,fki->fkd", a, np.tanh(z))

    y = model(shared_true, blocks_true)[1] + 0.01 * rng.normal(size=(N_FRAMES, n_groups, group))
    y.reshape(-1)[rng.choice(y.size, outliers, replace=False)] += 3.0

    def evaluate(shared, blocks, jacobian):
        z, value = model(shared, blocks)
        residuals = value - y
        if not jacobian:
            return residuals
        slope = a[None] * (1.0 - np.tanh(z) ** 2)[:, :, None, :]  # (F, K, d, i)
        return residuals, np.einsum("fkdi,kis->fkds", slope, m), np.einsum("fkdi,kib->fkdb", slope, n)

    return evaluate, shared_true, blocks_true


def _scipy(evaluate, priors, shared0, blocks0, lower=-np.inf, upper=np.inf, loss="linear", f_scale=1.0):
    n_prior_rows = N_SHARED

    def fun(x):
        shared, blocks = x[:N_SHARED], x[N_SHARED:].reshape(N_FRAMES, N_BLOCK)
        prior = (shared - priors.mean) / priors.sd
        block_prior = (priors.block_weight * (blocks - priors.block_mean)).ravel()
        return np.r_[evaluate(shared, blocks, False).ravel(), prior, block_prior]

    bounds = (
        np.r_[np.full(n_prior_rows, -np.inf), np.broadcast_to(lower, (N_FRAMES, N_BLOCK)).ravel()],
        np.r_[np.full(n_prior_rows, np.inf), np.broadcast_to(upper, (N_FRAMES, N_BLOCK)).ravel()],
    )
    x0 = np.clip(np.r_[shared0, blocks0.ravel()], bounds[0] + 1e-9, bounds[1] - 1e-9)
    result = least_squares(
        fun, x0, bounds=bounds, loss=loss, f_scale=f_scale, ftol=1e-15, xtol=1e-15, gtol=1e-15, max_nfev=5000
    )
    return result.x[:N_SHARED], result.x[N_SHARED:].reshape(N_FRAMES, N_BLOCK), result.cost


def _priors(sd: float, block_weight: float = 0.0) -> Priors:
    weight = np.zeros((N_FRAMES, N_BLOCK))
    weight[0] = block_weight  # one frame's block held near its mean, as the reference frames are
    return Priors(np.zeros(N_SHARED), np.full(N_SHARED, sd), np.full((N_FRAMES, N_BLOCK), 0.3), weight)


def _solve(evaluate, shared, blocks, priors, lower=-np.inf, upper=np.inf, loss_scale=None, **options):
    """Ours, run to tight tolerances unless told otherwise."""
    options = {"max_evaluations": 500, "ftol": 1e-14, "xtol": 1e-14, **options}
    return solve_blocks(evaluate, shared, blocks, priors, lower, upper, loss_scale=loss_scale, **options)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_least_squares_with_priors_matches_scipy(seed):
    evaluate, shared_true, blocks_true = _problem(seed)
    priors = _priors(sd=0.5, block_weight=2.0)
    start_shared, start_blocks = shared_true + 0.3, blocks_true - 0.3
    ours = _solve(evaluate, start_shared, start_blocks, priors)
    shared, blocks, cost = _scipy(evaluate, priors, start_shared, start_blocks)
    assert ours.cost == pytest.approx(cost, rel=1e-9)
    np.testing.assert_allclose(ours.shared, shared, atol=1e-6)
    np.testing.assert_allclose(ours.blocks, blocks, atol=1e-6)
    # The priors matter here: with them loosened the same data give another solution.
    loose = _solve(evaluate, start_shared, start_blocks, _priors(sd=1e3))
    assert np.abs(loose.shared - ours.shared).max() > 1e-2
    assert np.abs(loose.blocks[0] - ours.blocks[0]).max() > 1e-2


def test_bounds_on_the_blocks_match_scipy():
    evaluate, _, blocks_true = _problem(3)
    priors = _priors(sd=10.0)
    lower, upper = np.array([-0.4, -np.inf]), np.array([0.4, 0.5])  # several true blocks lie outside
    assert ((blocks_true < lower) | (blocks_true > upper)).sum() >= 3
    start = np.zeros((N_FRAMES, N_BLOCK))
    ours = _solve(evaluate, np.zeros(N_SHARED), start, priors, lower, upper)
    shared, blocks, cost = _scipy(evaluate, priors, np.zeros(N_SHARED), start, lower, upper)
    assert np.all((ours.blocks >= lower) & (ours.blocks <= upper))
    assert ((ours.blocks == lower) | (ours.blocks == upper)).sum() >= 2  # some bounds are active
    assert ours.cost == pytest.approx(cost, rel=1e-7)
    np.testing.assert_allclose(ours.blocks, blocks, atol=1e-5)
    np.testing.assert_allclose(ours.shared, shared, atol=1e-5)


def test_soft_l1_matches_scipy():
    # One-coordinate groups, so that the loss per group is SciPy's loss per residual.
    evaluate, shared_true, blocks_true = _problem(5, group=1, outliers=3, n_groups=N_GROUPS * GROUP)
    priors = _priors(sd=1e6)
    # Robust costs have several minima: both start near the true one.
    start_shared, start_blocks = shared_true + 0.05, blocks_true - 0.05
    ours = _solve(evaluate, start_shared, start_blocks, priors, loss_scale=0.05)
    shared, _, cost = _scipy(evaluate, priors, start_shared, start_blocks, loss="soft_l1", f_scale=0.05)
    assert ours.cost == pytest.approx(cost, rel=1e-7)
    np.testing.assert_allclose(ours.shared, shared, atol=1e-5)


def test_soft_l1_groups_hold_the_fit_against_outlying_groups():
    evaluate, shared_true, blocks_true = _problem(6, outliers=5)
    priors = _priors(sd=1e6)
    start = (shared_true + 0.2, blocks_true - 0.2, priors)
    robust = _solve(evaluate, *start, loss_scale=0.03)
    plain = _solve(evaluate, *start)
    robust_error = np.abs(robust.shared - shared_true).max()
    assert robust_error < 0.5 * np.abs(plain.shared - shared_true).max()
    assert robust.converged


def test_a_solution_is_left_where_it_is():
    evaluate, shared_true, blocks_true = _problem(7)
    priors = _priors(sd=1e6)
    first = _solve(evaluate, shared_true, blocks_true, priors, ftol=1e-15, xtol=1e-15)
    again = _solve(evaluate, first.shared, first.blocks, priors, ftol=1e-6, xtol=1e-9)
    np.testing.assert_allclose(again.shared, first.shared, atol=1e-9)
    assert again.evaluations <= 3


def test_a_linear_problem_is_solved_in_a_few_exact_steps():
    """Residuals linear in the unknowns: the minimum is the normal equations' solution (closed form), and
    exact steps reach it in a few evaluations, as the damping falls (an inexact Schur step would not)."""
    rng = np.random.default_rng(8)
    a = rng.normal(size=(N_FRAMES, N_GROUPS, GROUP, N_SHARED))
    b = rng.normal(size=(N_FRAMES, N_GROUPS, GROUP, N_BLOCK))
    y = rng.normal(size=(N_FRAMES, N_GROUPS, GROUP))

    def evaluate(shared, blocks, jacobian):
        residuals = a @ shared + np.einsum("fkdb,fb->fkd", b, blocks) - y
        return (residuals, a, b) if jacobian else residuals

    priors = _priors(sd=2.0, block_weight=1.5)
    ours = _solve(evaluate, np.zeros(N_SHARED), np.zeros((N_FRAMES, N_BLOCK)), priors, max_evaluations=100, ftol=1e-12)
    # The same least squares as one dense system: misfit rows, then the priors' rows.
    n = N_SHARED + N_FRAMES * N_BLOCK
    rows, rhs = [], []
    for f in range(N_FRAMES):
        block = np.zeros((N_GROUPS * GROUP, n))
        block[:, :N_SHARED] = a[f].reshape(-1, N_SHARED)
        block[:, N_SHARED + f * N_BLOCK : N_SHARED + (f + 1) * N_BLOCK] = b[f].reshape(-1, N_BLOCK)
        rows.append(block)
        rhs.append(y[f].ravel())
    rows.append(np.c_[np.diag(1.0 / priors.sd), np.zeros((N_SHARED, n - N_SHARED))])
    rhs.append(priors.mean / priors.sd)
    weight = priors.block_weight.ravel()
    rows.append(np.c_[np.zeros((len(weight), N_SHARED)), np.diag(weight)])
    rhs.append(weight * priors.block_mean.ravel())
    exact = np.linalg.lstsq(np.vstack(rows), np.concatenate(rhs), rcond=None)[0]
    np.testing.assert_allclose(ours.shared, exact[:N_SHARED], atol=1e-8)
    np.testing.assert_allclose(ours.blocks, exact[N_SHARED:].reshape(N_FRAMES, N_BLOCK), atol=1e-8)
    assert ours.evaluations <= 8


@pytest.mark.parametrize("hold", [False, True])
def test_the_eliminated_step_is_the_dense_normal_equations_step(hold):
    """The Schur-complement step equals the dense solve of the damped normal equations; a held block
    coordinate takes no step and the others solve the system without it."""
    rng = np.random.default_rng(9)
    js = rng.normal(size=(N_FRAMES, 12, N_SHARED))
    jb = rng.normal(size=(N_FRAMES, 12, N_BLOCK))
    u = js.reshape(-1, N_SHARED).T @ js.reshape(-1, N_SHARED)
    v = np.matmul(jb.transpose(0, 2, 1), jb)
    coupling = np.matmul(js.transpose(0, 2, 1), jb)
    grad_shared, grad_block = rng.normal(size=N_SHARED), rng.normal(size=(N_FRAMES, N_BLOCK))
    held = np.zeros((N_FRAMES, N_BLOCK), bool)
    if hold:
        held[[1, 4], [0, 1]] = True
    damping = 0.1
    d_shared, d_block = _damped_step(u, v, coupling, grad_shared, grad_block, held, damping)
    n = N_SHARED + N_FRAMES * N_BLOCK
    dense = np.zeros((n, n))
    dense[:N_SHARED, :N_SHARED] = u
    for f in range(N_FRAMES):
        cols = slice(N_SHARED + f * N_BLOCK, N_SHARED + (f + 1) * N_BLOCK)
        dense[cols, cols] = v[f]
        dense[:N_SHARED, cols] = coupling[f]
        dense[cols, :N_SHARED] = coupling[f].T
    dense += damping * np.diag(np.diag(dense))  # Marquardt's scaling
    keep = np.r_[np.ones(N_SHARED, bool), ~held.ravel()]
    gradient = np.r_[grad_shared, grad_block.ravel()]
    step = np.zeros(n)
    step[keep] = np.linalg.solve(dense[np.ix_(keep, keep)], -gradient[keep])
    np.testing.assert_allclose(d_shared, step[:N_SHARED], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(d_block.ravel(), step[N_SHARED:], rtol=1e-9, atol=1e-12)
