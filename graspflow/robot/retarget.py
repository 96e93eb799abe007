"""Retargeting onto a robot hand: fingertip targets solved by damped least squares (the joint table is
:mod:`graspflow.robot.joint_table`).

The tip solvers minimise ``sum_r w_r^2 |sum_s A_rs x_s(q) - t_r|^2`` over the hand's free coordinates
(its free joints; coupled joints move with their leader, :mod:`graspflow.robot.coupling`), where
``x_s`` are the fingertip sites (model frame). ``A`` = identity is position retargeting; rows that take
the thumb tip from a finger tip are DexPilot's inter-finger vectors. Each iteration is a
Levenberg-Marquardt step on ``mj_jacSite`` Jacobians (the damping grows when a step raises the cost and
shrinks when it lowers it); joint limits hold by projection, and a joint at a limit that the step
pushes outward is held there for that step (an active set), so that the others still converge.

With position rows each digit is its own least-squares problem (no coordinate moves two tips): the
digits of a whole batch of postures are then solved side by side, each with its own damping and its
own stop, one kinematics pass per posture and iteration. For sequences each frame starts from the
previous solution and a smoothness term pulls towards it.

A solution whose digits pass through each other is then separated: Gauss-Newton steps on the tip
objective plus, for every pair of the hand's own geoms closer than ``clearance``, a residual of
``separation_weight`` times the distance missing (:mod:`graspflow.robot.separation`), until no pair
overlaps. The tips move as little as the separation allows.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from graspflow.robot.digit_steps import judge, load_kernels, propose
from graspflow.robot.hand import RobotHand
from graspflow.robot.separation import SelfContacts
from graspflow.robot.steps import DigitBlocks, bounded_step


@dataclass(frozen=True)
class SolverOptions:
    damping: float = 1e-3  # metres: the initial Levenberg-Marquardt damping
    max_iterations: int = 100
    tolerance: float = 1e-7  # metres: stop once every objective row is this close
    smoothness: float = 0.0  # m^2/rad^2: weight of |q - q_previous|^2 in sequences
    restart_above: float | None = 5e-3  # metres: a cold-started digit this far off may be solved again
    settle: float = 1e-4  # a step that lowers the cost by less than this fraction ends the solve
    clearance: float | None = 5e-4  # metres: separated digits end this far apart (None: no separation)
    separation_weight: float = 10.0  # a millimetre of missing clearance costs as much as this many of tip error
    separation_iterations: int = 30
    overlap_tolerance: float = 2e-4  # metres: a self-overlap this shallow counts as clear


@dataclass(frozen=True)
class Objective:
    """Rows of the tip objective: ``rows`` (r, n_sites) combine the sites, ``weights`` (r,) scale them."""

    rows: np.ndarray
    weights: np.ndarray

    @classmethod
    def positions(cls, n_sites: int) -> Objective:
        return cls(np.eye(n_sites), np.ones(n_sites))

    def targets(self, points: np.ndarray) -> np.ndarray:
        """The objective's target rows for site targets (n_sites, 3)."""
        return self.rows @ points


SEED_SAMPLES = 1024  # sampled postures that restart far-off digits


class TipSolver:
    """Damped least squares of fingertip targets over a hand's free joints."""

    def __init__(self, hand: RobotHand, objective: Objective | None = None, options: SolverOptions | None = None):
        self.hand = hand
        self.options = options or SolverOptions()
        self.objective = objective or Objective.positions(len(hand.site_ids))
        self._model, self._data = hand.model, mujoco.MjData(hand.model)
        coupling = hand.coupling
        self._coupling = coupling
        self._free = hand.free  # coordinates the solver moves
        self._lower, self._upper = coupling.lower[self._free], coupling.upper[self._free]
        # d tips / d free coordinates = d tips / d hinges @ d hinges / d coordinates
        if coupling.is_identity:
            self._dofs, self._joint_map = hand.dof_index[self._free], None
        else:
            self._dofs, self._joint_map = hand.dof_index, coupling.matrix[:, self._free]
        self._jac = np.zeros((len(hand.site_ids), 3, hand.model.nv))
        self._weighted_rows = self.objective.rows * self.objective.weights[:, None]
        # the free coordinates that move each tip (a fixed wrist moves them all, but never moves)
        self._digit_coordinates = [
            np.intersect1d(coupling.moved_by(hand.chain(site)), self._free) for site in hand.site_ids
        ]
        shared = sum(len(c) for c in self._digit_coordinates) != len(np.unique(np.concatenate(self._digit_coordinates)))
        self._independent_digits = np.array_equal(self.objective.rows, np.eye(len(hand.site_ids))) and not shared
        if self._independent_digits:
            self._blocks = DigitBlocks(self._digit_coordinates, self._free, self._lower, self._upper)
            load_kernels(*self._blocks.index.shape)
        self._reweight_blocks()
        self._samples = None
        self._tip_trees = None
        self._last = None  # the coordinates, tips and Jacobians of the last solution
        clearance = self.options.clearance
        self._contacts = None if clearance is None else SelfContacts(hand.model, hand.qpos_index, clearance)

    def reweight(self, weights: np.ndarray) -> None:
        """New row weights for the next solves (DexPilot's pinch weights change per posture)."""
        self.objective = Objective(self.objective.rows, np.asarray(weights, dtype=float))
        self._weighted_rows = self.objective.rows * self.objective.weights[:, None]
        self._reweight_blocks()
        self._last = None

    def _reweight_blocks(self) -> None:
        if self._independent_digits:  # each digit's Jacobian block: its row weight, padding zeroed
            self._block_weights = self._blocks.real[:, None, :] * self.objective.weights[:, None, None]

    def _positions(self, z: np.ndarray, jacobian: bool) -> np.ndarray:
        m, d = self._model, self._data
        d.qpos[self.hand.qpos_index] = self._coupling.joint_values(z)
        mujoco.mj_kinematics(m, d)
        if jacobian:
            mujoco.mj_comPos(m, d)
            for k, site in enumerate(self.hand.site_ids):
                mujoco.mj_jacSite(m, d, self._jac[k], None, site)
        return d.site_xpos[self.hand.site_ids]

    def _free_jacobian(self) -> np.ndarray:
        """(n_sites, 3, n_free) from the last Jacobian evaluation."""
        jac = self._jac[:, :, self._dofs]
        return jac if self._joint_map is None else jac @ self._joint_map

    def positions_and_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Tip positions (n_sites, 3) and their Jacobian (n_sites * 3, n_free) over the free coordinates."""
        positions = self._positions(self._coupling.coordinate_values(q), True).copy()
        return positions, self._free_jacobian().reshape(-1, len(self._free)).copy()

    def _residual(self, sites: np.ndarray, target_rows: np.ndarray) -> np.ndarray:
        return self.objective.weights[:, None] * (self.objective.rows @ sites - target_rows)

    def solve(self, target_rows: np.ndarray, start: np.ndarray, previous: np.ndarray | None = None):
        """The posture (all hinges) whose tips best meet ``target_rows`` (r, 3), from the posture
        ``start``, its digits separated; the fixed joints keep their ``start`` values. Returns (q,
        iterations)."""
        q, iterations = self._solve(target_rows, start, previous, None)
        separated, moved = self.separate(q, target_rows)
        if moved:
            self._last = None  # the solution moved: the next warm start evaluates afresh
        return separated, iterations

    def _deepest(self, z: np.ndarray) -> float:
        """The deepest overlap (m, >= 0) of the hand's own geoms at coordinates ``z``."""
        distances, _ = self._contacts.distances(self._coupling.joint_values(z), False)
        return max(0.0, -float(distances.min(initial=0.0)))

    def overlaps(self, q: np.ndarray) -> bool:
        """Whether two of the hand's own geoms overlap in posture ``q`` by more than ``overlap_tolerance``."""
        if self._contacts is None:
            return False
        return (
            self._deepest(self._coupling.coordinate_values(np.asarray(q, dtype=float))) > self.options.overlap_tolerance
        )

    def separate(self, q: np.ndarray, target_rows: np.ndarray) -> tuple[np.ndarray, bool]:
        """``(q, False)`` when no two of the hand's geoms overlap in ``q``; else the posture near it whose
        geoms are ``clearance`` apart, its tips kept near ``target_rows`` (the module's note), and True.

        Where the steps end in a local minimum with the digits still inside each other (a thumb deep in
        the palm: the contact normals lead nowhere), the posture backs off along the straight line to the
        open hand to the first posture that is clear, and the tips are pulled back from there with the
        clearance kept."""
        if not self.overlaps(q):
            return q, False
        coupling, tolerance = self._coupling, self.options.overlap_tolerance
        z = self._separation_steps(coupling.coordinate_values(np.asarray(q, dtype=float)), target_rows, True)
        if self._deepest(z) > tolerance:
            clear = self._clear_towards_rest(z)
            pulled = self._separation_steps(clear, target_rows, False)
            z = pulled if self._deepest(pulled) <= tolerance else clear
        return coupling.joint_values(z), True

    def _clear_towards_rest(self, z: np.ndarray) -> np.ndarray:
        """The posture nearest ``z`` on the line to the open hand (rest) whose geoms do not overlap, by
        bisection (the rest itself if none nearer is clear)."""
        rest = self._coupling.coordinate_values(self.hand.rest)
        low, high = 0.0, 1.0  # overlapping at low, clear at high
        for _ in range(12):
            middle = (low + high) / 2
            if self._deepest(z + middle * (rest - z)) > self.options.overlap_tolerance:
                low = middle
            else:
                high = middle
        return z + high * (rest - z)

    def _separation_steps(self, z: np.ndarray, target_rows: np.ndarray, until_clear: bool) -> np.ndarray:
        """Levenberg-Marquardt on the tip residuals and ``separation_weight`` x the missing clearance of
        every pair closer than ``clearance``; ``until_clear``: stop once nothing overlaps."""
        opts, coupling, free = self.options, self._coupling, self._free
        weight, damping = opts.separation_weight, opts.damping**2
        z = z.copy()

        def residual_at(z: np.ndarray, gradients: bool):
            distances, rows = self._contacts.distances(coupling.joint_values(z), gradients)
            sites = self._positions(z, gradients)
            residual = np.r_[self._residual(sites, target_rows).ravel(), weight * (opts.clearance - distances)]
            return residual, distances, rows

        residual, distances, rows = residual_at(z, True)
        for _ in range(opts.separation_iterations):
            if until_clear and -distances.min(initial=0.0) <= opts.overlap_tolerance:
                break
            tip_jac = np.tensordot(self._weighted_rows, self._free_jacobian(), axes=(1, 0)).reshape(-1, len(free))
            pair_jac = rows[:, self._dofs]
            if self._joint_map is not None:
                pair_jac = pair_jac @ self._joint_map
            jac = np.vstack([tip_jac, -weight * pair_jac])
            step = bounded_step(jac.T @ jac, jac.T @ residual, damping, z[free], self._lower, self._upper)
            trial = z.copy()
            trial[free] = np.clip(z[free] + step, self._lower, self._upper)
            trial_residual, _, _ = residual_at(trial, False)
            if trial_residual @ trial_residual < residual @ residual:
                gain = residual @ residual - trial_residual @ trial_residual
                z, damping = trial, max(damping / 3.0, 1e-12)
                residual, distances, rows = residual_at(z, True)
                if gain <= opts.settle * (residual @ residual):
                    break
            else:
                damping *= 4.0
                if damping > 1e2:
                    break
        return z

    def _solve(self, target_rows, start, previous, digits):
        """``solve``; with independent digits only those of the mask ``digits`` (None: all) move."""
        opts = self.options
        coupling = self._coupling
        z = np.clip(coupling.coordinate_values(np.asarray(start, dtype=float)), coupling.lower, coupling.upper)
        free = self._free
        anchor = None if previous is None or opts.smoothness <= 0 else coupling.coordinate_values(previous)[free]
        mu = opts.smoothness if anchor is not None else 0.0
        if self._independent_digits:
            batch_anchor = None if anchor is None else anchor[None]
            batch_digits = None if digits is None else np.asarray(digits, dtype=bool)[None]
            z, iterations = self._solve_digits(target_rows[None], z[None], batch_anchor, mu, batch_digits)
            return coupling.joint_values(z[0]), iterations
        residual = self._residual(self._positions(z, True), target_rows)
        cost = float(np.sum(residual**2)) + (mu * float(np.sum((z[free] - anchor) ** 2)) if mu else 0.0)
        damping = opts.damping**2
        eye = np.eye(len(free))
        iterations = 0
        for iterations in range(1, opts.max_iterations + 1):  # noqa: B007 (the count is returned)
            if np.max(np.abs(residual)) < opts.tolerance and not mu:
                break
            jac = np.tensordot(self._weighted_rows, self._free_jacobian(), axes=(1, 0)).reshape(-1, len(free))
            gradient = jac.T @ residual.ravel()
            hessian = jac.T @ jac
            if mu:
                gradient = gradient + mu * (z[free] - anchor)
                hessian = hessian + mu * eye
            step = bounded_step(hessian, gradient, damping, z[free], self._lower, self._upper)
            trial = z.copy()
            trial[free] = np.clip(z[free] + step, self._lower, self._upper)
            trial_residual = self._residual(self._positions(trial, False), target_rows)
            trial_cost = float(np.sum(trial_residual**2))
            if mu:
                trial_cost += mu * float(np.sum((trial[free] - anchor) ** 2))
            if trial_cost < cost:
                gain = cost - trial_cost
                z, cost = trial, trial_cost
                damping = max(damping / 3.0, 1e-12)
                residual = self._residual(self._positions(z, True), target_rows)
                # a local minimum (an unreachable target): the step no longer lowers the cost noticeably
                if np.max(np.abs(step)) < 1e-9 or gain <= opts.settle * cost:
                    break
            else:
                damping *= 4.0
                if damping > 1e2:
                    break
        return coupling.joint_values(z), iterations

    def _evaluate(self, z: np.ndarray, postures: np.ndarray, positions: np.ndarray, jacobians: np.ndarray) -> None:
        """Fill ``positions`` (B, n_sites, 3) and the weighted digit Jacobians ``jacobians`` (B, n_sites,
        3, K) of the coordinates ``z`` (B, n_coords) for the batch rows ``postures``."""
        if not len(postures):
            return
        full = np.empty((len(postures), *self._jac.shape))
        for k, b in enumerate(postures):
            positions[b] = self._positions(z[b], True)
            full[k] = self._jac
        jac = full[:, :, :, self._dofs]
        if self._joint_map is not None:
            jac = jac @ self._joint_map
        # (B, n_sites, 3, K): each digit's columns, the padding zeroed
        blocks = jac[
            :, self._blocks.rows[:, :, None], np.arange(3)[None, :, None], self._blocks.index_or_zero[:, None, :]
        ]
        jacobians[postures] = blocks * self._block_weights

    def _solve_digits(self, target_rows, z, anchor, mu, digits):
        """Levenberg-Marquardt on a batch of postures (B, n_sites, 3 targets; coordinates z (B, n_coords)),
        each digit of each posture apart: a digit's tip depends on its own coordinates only, so each keeps
        its own damping, accepts or rejects its own steps and stops on its own, and the linear algebra of
        the whole batch is done at once. Returns the coordinates and the iterations of the slowest."""
        opts, blocks = self.options, self._blocks
        z = np.array(z, dtype=float)
        batch = len(z)
        weights = self.objective.weights[None, :, None]
        # C-ordered arrays throughout: the compiled halves are specialised (and cached) for that layout alone
        target_rows = np.ascontiguousarray(target_rows, dtype=float)
        zb = np.ascontiguousarray(z[:, self._free][:, blocks.index_or_zero] * blocks.real)
        if anchor is not None:
            anchor = np.ascontiguousarray(anchor[:, blocks.index_or_zero] * blocks.real)
        if self._last is not None and np.array_equal(self._last[0], z):
            # a warm start from the last solution (a sequence's previous frame): its tips and Jacobians hold
            positions, jac = self._last[1].copy(), self._last[2].copy()
        else:
            positions = np.empty(target_rows.shape)
            jac = np.empty((*target_rows.shape, blocks.index.shape[1]))
            self._evaluate(z, np.arange(batch), positions, jac)
        residual = weights * (positions - target_rows)
        cost = np.sum(residual**2, axis=2)
        if mu:
            cost = cost + mu * np.sum((zb - anchor) ** 2, axis=2)
        damping = np.full(cost.shape, opts.damping**2)
        done = np.zeros(cost.shape, dtype=bool) if digits is None else ~np.asarray(digits, dtype=bool)
        trial_positions, trial_jac = positions.copy(), jac.copy()
        if anchor is None:
            anchor = np.zeros_like(zb)
        iterations = 0
        for iterations in range(1, opts.max_iterations + 1):  # noqa: B007 (the count is returned)
            if not mu:
                done |= np.max(np.abs(residual), axis=2) < opts.tolerance
            trial, step, moving = propose(
                jac, residual, zb, anchor, mu, damping, done, cost, blocks.real, blocks.lower, blocks.upper, opts.settle
            )
            if not moving:
                break
            trial_z = z.copy()
            trial_z[:, blocks.coordinates] = trial[:, blocks.real]
            self._evaluate(trial_z, np.flatnonzero(~done.all(axis=1)), trial_positions, trial_jac)
            judge(
                trial, step, trial_positions, trial_jac, target_rows, self.objective.weights, anchor, mu, opts.settle,
                zb, positions, jac, residual, cost, damping, done,
            )  # fmt: skip
            z[:, blocks.coordinates] = zb[:, blocks.real]
        self._last = (z.copy(), positions, jac)
        return z, iterations

    def _sample_table(self) -> tuple[np.ndarray, np.ndarray]:
        """Quasi-random postures of the free coordinates (a scrambled Sobol set, fixed seed) and their
        fingertips: where a digit that ends far off starts again."""
        if self._samples is None:
            from scipy.stats import qmc

            coupling, free = self._coupling, self._free
            unit = qmc.Sobol(len(free), scramble=True, seed=0).random(SEED_SAMPLES)
            z = np.tile(coupling.coordinate_values(self.hand.rest), (SEED_SAMPLES, 1))
            z[:, free] = self._lower + unit * (self._upper - self._lower)
            tips = np.array([self.hand.tips(coupling.joint_values(x)) for x in z])
            self._samples = (z, tips)
        return self._samples

    def tip_errors(self, q: np.ndarray, site_targets: np.ndarray) -> np.ndarray:
        """Distance of each fingertip from its target (metres)."""
        return np.linalg.norm(self.hand.tips(q) - site_targets, axis=1)

    def solve_cold(self, site_targets: np.ndarray, start: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One posture from ``start`` and its tip errors (see :meth:`solve_many`)."""
        postures, errors = self.solve_many(np.asarray(site_targets)[None], start)
        return postures[0], errors[0]

    def solve_many(self, site_targets: np.ndarray, start: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Independent postures, each cold-started from ``start``: joints (N, n) and tip errors (N, n_sites).

        A digit left farther than ``restart_above`` from its target is solved again from the sampled
        posture (:meth:`_sample_table`) whose tip is nearest its target, when that sample is already
        closer than the solution: a local minimum to leave. A target out of the digit's reach leaves the
        solution closer than any sample, and is not solved again.
        """
        site_targets = np.asarray(site_targets, dtype=float)
        n = len(site_targets)
        coupling = self._coupling
        if not self._independent_digits:
            postures = np.array([self._solve_general_cold(t, start) for t in site_targets]).reshape(n, -1)
            return postures, np.array([self.tip_errors(q, t) for q, t in zip(postures, site_targets, strict=True)])
        z0 = np.clip(coupling.coordinate_values(np.asarray(start, dtype=float)), coupling.lower, coupling.upper)
        rows = self.objective.targets(np.moveaxis(site_targets, 0, 1).reshape(len(self.hand.site_ids), -1))
        target_rows = np.moveaxis(rows.reshape(len(self.hand.site_ids), n, 3), 1, 0)
        z, _ = self._solve_digits(target_rows, np.tile(z0, (n, 1)), None, 0.0, None)
        errors = self._errors(z, site_targets)
        if self.options.restart_above is not None:
            z, errors = self._restart_far_digits(z, errors, site_targets, target_rows)
        postures = coupling.joint_values(z)
        for k in range(n):
            separated, moved = self.separate(postures[k], target_rows[k])
            if moved:
                postures[k], errors[k] = separated, self.tip_errors(separated, site_targets[k])
        return postures, errors

    def _errors(self, z: np.ndarray, site_targets: np.ndarray) -> np.ndarray:
        postures = self._coupling.joint_values(z)
        return np.array([self.tip_errors(q, t) for q, t in zip(postures, site_targets, strict=True)])

    def _nearest_samples(self, site_targets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per posture and site, the sampled posture whose tip is nearest the target, and that distance
        (N, n_sites): one k-d tree per site, built once (a dense samples x N x sites array grows with N)."""
        from scipy.spatial import cKDTree

        _, sample_tips = self._sample_table()
        if self._tip_trees is None:
            self._tip_trees = [cKDTree(sample_tips[:, site]) for site in range(sample_tips.shape[1])]
        found = [tree.query(site_targets[:, site]) for site, tree in enumerate(self._tip_trees)]
        distances = np.column_stack([d for d, _ in found])
        return np.column_stack([i for _, i in found]), distances

    def _restart_far_digits(self, z, errors, site_targets, target_rows):
        samples_z, _ = self._sample_table()
        nearest, distances = self._nearest_samples(site_targets)
        closer = distances < errors
        again = (errors > self.options.restart_above) & closer
        postures = np.flatnonzero(again.any(axis=1))
        if not len(postures):
            return z, errors
        start = z[postures].copy()
        for k, b in enumerate(postures):
            for digit in np.flatnonzero(again[b]):
                coordinates = self._digit_coordinates[digit]
                start[k, coordinates] = samples_z[nearest[b, digit], coordinates]
        solved, _ = self._solve_digits(target_rows[postures], start, None, 0.0, again[postures])
        new_errors = self._errors(solved, site_targets[postures])
        for k, b in enumerate(postures):
            for digit in np.flatnonzero(again[b] & (new_errors[k] < errors[b])):
                coordinates = self._digit_coordinates[digit]
                z[b, coordinates] = solved[k, coordinates]
                errors[b, digit] = new_errors[k, digit]
        return z, errors

    def _solve_general_cold(self, site_targets: np.ndarray, start: np.ndarray) -> np.ndarray:
        """Coupled rows (DexPilot's vectors): from ``start``, and again from the sample nearest in all
        tips when a tip ends farther than ``restart_above``; the better of the two."""
        rows = self.objective.targets(site_targets)
        q, _ = self.solve(rows, start)
        errors = self.tip_errors(q, site_targets)
        if self.options.restart_above is None or np.all(errors <= self.options.restart_above):
            return q
        samples_z, sample_tips = self._sample_table()
        z = self._coupling.coordinate_values(np.asarray(start, dtype=float)).copy()
        nearest = int(np.argmin(np.sum((sample_tips - site_targets) ** 2, axis=(1, 2))))
        z[self._free] = samples_z[nearest, self._free]
        other, _ = self.solve(rows, self._coupling.joint_values(z))
        return other if self.tip_errors(other, site_targets).sum() < errors.sum() else q

    def solve_sequence(self, site_targets: np.ndarray, start: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """A movement: each frame warm-started from the previous solution and pulled towards it."""
        site_targets = np.asarray(site_targets, dtype=float)
        postures = np.empty((len(site_targets), len(self.hand.joints)))
        errors = np.empty((len(site_targets), len(self.hand.site_ids)))
        previous = None
        current = np.asarray(start, dtype=float)
        for k, targets in enumerate(site_targets):
            current, _ = self.solve(self.objective.targets(targets), current, previous)
            postures[k], previous = current, current
            if self._independent_digits and self._last is not None:  # the solver's own tips at the solution
                errors[k] = np.linalg.norm(self._last[1][0] - targets, axis=1)
            else:
                errors[k] = self.tip_errors(current, targets)
        return postures, errors
