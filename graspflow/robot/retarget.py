"""Retargeting onto a robot hand: the joint table, and fingertip targets solved by damped least squares.

The tip solvers minimise ``sum_r w_r^2 |sum_s A_rs x_s(q) - t_r|^2`` over the hand's free coordinates
(its free joints; coupled joints move with their leader, :mod:`graspflow.robot.coupling`), where
``x_s`` are the fingertip sites (model frame). ``A`` = identity is position retargeting; rows that take
the thumb tip from a finger tip are DexPilot's inter-finger vectors. Each iteration is a
Levenberg-Marquardt step on ``mj_jacSite`` Jacobians (the damping grows when a step raises the cost and
shrinks when it lowers it); joint limits hold by projection, and a joint at a limit that the step
pushes outward is held there for that step (an active set), so that the others still converge.
For sequences each frame starts from the previous solution and a smoothness term pulls towards it.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from graspflow.robot.hand import RobotHand


@dataclass(frozen=True)
class SolverOptions:
    damping: float = 1e-3  # metres: the initial Levenberg-Marquardt damping
    max_iterations: int = 100
    tolerance: float = 1e-7  # metres: stop once every objective row is this close
    smoothness: float = 0.0  # m^2/rad^2: weight of |q - q_previous|^2 in sequences
    restart_above: float | None = 5e-3  # metres: a cold-started digit this far off is solved again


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
        self._digit_coordinates = [coupling.moved_by(hand.chain(site)) for site in hand.site_ids]
        shared = sum(len(c) for c in self._digit_coordinates) != len(np.unique(np.concatenate(self._digit_coordinates)))
        self._independent_digits = np.array_equal(self.objective.rows, np.eye(len(hand.site_ids))) and not shared

    def reweight(self, weights: np.ndarray) -> None:
        """New row weights for the next solves (DexPilot's pinch weights change per posture)."""
        self.objective = Objective(self.objective.rows, np.asarray(weights, dtype=float))
        self._weighted_rows = self.objective.rows * self.objective.weights[:, None]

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
        ``start``; the fixed joints keep their ``start`` values. Returns (q, iterations)."""
        opts = self.options
        coupling = self._coupling
        z = np.clip(coupling.coordinate_values(np.asarray(start, dtype=float)), coupling.lower, coupling.upper)
        free = self._free
        anchor = None if previous is None or opts.smoothness <= 0 else coupling.coordinate_values(previous)[free]
        mu = opts.smoothness if anchor is not None else 0.0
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
            step = _bounded_step(hessian, gradient, damping, z[free], self._lower, self._upper)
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
                if np.max(np.abs(step)) < 1e-9 or gain <= 1e-6 * cost:
                    break
            else:
                damping *= 4.0
                if damping > 1e2:
                    break
        return coupling.joint_values(z), iterations

    def tip_errors(self, q: np.ndarray, site_targets: np.ndarray) -> np.ndarray:
        """Distance of each fingertip from its target (metres)."""
        return np.linalg.norm(self.hand.tips(q) - site_targets, axis=1)

    def solve_cold(self, site_targets: np.ndarray, start: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One posture from ``start``; a digit left farther than ``restart_above`` from its target is solved
        again from the hand's other starts (rest, a quarter and three quarters of each range), keeping
        per digit the closest solution (the digits are independent when the rows are positions and no
        coordinate moves two digits)."""
        q, _ = self.solve(self.objective.targets(site_targets), start)
        errors = self.tip_errors(q, site_targets)
        if self.options.restart_above is None or np.all(errors <= self.options.restart_above):
            return q, errors
        independent = self._independent_digits
        for other in self._restarts(start):
            candidate, _ = self.solve(self.objective.targets(site_targets), other)
            candidate_errors = self.tip_errors(candidate, site_targets)
            if independent:
                z, other_z = self._coupling.coordinate_values(q), self._coupling.coordinate_values(candidate)
                for digit in np.flatnonzero(candidate_errors < errors):
                    z[self._digit_coordinates[digit]] = other_z[self._digit_coordinates[digit]]
                    errors[digit] = candidate_errors[digit]
                q = self._coupling.joint_values(z)
            elif candidate_errors.sum() < errors.sum():
                q, errors = candidate, candidate_errors
            if np.all(errors <= self.options.restart_above):
                break
        return q, errors

    def _restarts(self, start: np.ndarray) -> list[np.ndarray]:
        """Other starts (postures): the free coordinates at rest, a quarter and three quarters of their range."""
        hand, free, coupling = self.hand, self._free, self._coupling
        starts = []
        for fraction in (None, 0.25, 0.75):
            z = coupling.coordinate_values(np.array(start, dtype=float))
            rest = coupling.coordinate_values(hand.rest)
            z[free] = rest[free] if fraction is None else self._lower + fraction * (self._upper - self._lower)
            starts.append(coupling.joint_values(z))
        return starts

    def solve_many(self, site_targets: np.ndarray, start: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Independent postures (cold start from ``start`` each): joints (N, n) and tip errors (N, n_sites)."""
        site_targets = np.asarray(site_targets, dtype=float)
        postures = np.empty((len(site_targets), len(self.hand.joints)))
        errors = np.empty((len(site_targets), len(self.hand.site_ids)))
        for k, targets in enumerate(site_targets):
            postures[k], errors[k] = self.solve_cold(targets, start)
        return postures, errors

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
            errors[k] = self.tip_errors(current, targets)
        return postures, errors


def _bounded_step(hessian, gradient, damping, q, lower, upper) -> np.ndarray:
    """The damped Gauss-Newton step, with joints at a limit that it pushes outward held at that limit."""
    n = len(q)
    held = np.zeros(n, dtype=bool)
    step = np.zeros(n)
    for _ in range(3):
        keep = ~held
        h = hessian[np.ix_(keep, keep)] + damping * np.eye(int(keep.sum()))
        step[:] = 0.0
        step[keep] = -np.linalg.solve(h, gradient[keep])
        outward = ((q <= lower + 1e-12) & (step < 0)) | ((q >= upper - 1e-12) & (step > 0))
        if not np.any(outward & keep):
            break
        held |= outward
    return step


@dataclass(frozen=True)
class JointTable:
    """Robot joint = offset + sum of gain * source joint, for the robot joints the table names."""

    robot_joints: tuple[str, ...]
    source_joints: tuple[str, ...]
    gains: np.ndarray  # (n_robot, n_source)
    offsets: np.ndarray  # (n_robot,)

    @classmethod
    def from_spec(cls, table: dict[str, dict[str, float]]) -> JointTable:
        robot = tuple(table)
        sources = tuple(dict.fromkeys(j for terms in table.values() for j in terms if j != "offset"))
        gains = np.zeros((len(robot), len(sources)))
        offsets = np.zeros(len(robot))
        for r, terms in enumerate(table.values()):
            for source, value in terms.items():
                if source == "offset":
                    offsets[r] = value
                else:
                    gains[r, sources.index(source)] = value
        return cls(robot, sources, gains, offsets)

    def apply(self, hand: RobotHand, angles: np.ndarray, source_joints: tuple[str, ...]) -> tuple[np.ndarray, list]:
        """Hinge postures (N, n) of ``angles`` (N, len(source_joints)); a robot joint whose source joints
        the data lacks stays at the hand's rest, and is returned in the list of joints held at rest.
        Joints that follow another are set from their leader, whatever the table says of them."""
        angles = np.atleast_2d(np.asarray(angles, dtype=float))
        column = {j: k for k, j in enumerate(source_joints)}
        postures = np.tile(hand.rest, (len(angles), 1))
        held = []
        for r, joint in enumerate(self.robot_joints):
            used = [s for s, gain in zip(self.source_joints, self.gains[r], strict=True) if gain != 0.0]
            if any(s not in column for s in used):
                held.append(joint)
                continue
            value = self.offsets[r] + sum(
                self.gains[r, self.source_joints.index(s)] * angles[:, column[s]] for s in used
            )
            postures[:, hand.joints.index(joint)] = value
        # coupled joints follow their leader (a table names the leaders)
        return np.clip(hand.coupling.enforce(postures), hand.lower, hand.upper), held
