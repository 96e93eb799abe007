"""Multiple Eigenspaces (Leonardis, Bischof and Maver 2002) as the eigenspaces paper adapts it to hand postures
(section 3).

An eigenspace is a mean posture plus ``d`` orthonormal directions of largest variance of its member
postures. The fit grows many small seeds (3.1.1), lets each grow independently (3.1.2.1), keeps every
posture in at most the two eigenspaces that reconstruct it best (3.3.1), selects a subset of eigenspaces
by minimum description length (3.1.2.2 with the savings of 3.3.2), and cycles until none grows; a final
unification (3.3.3) drops the order-0 eigenspaces and gives each posture to one eigenspace at most.

Units: every error (delta, rho) is compared with thresholds that are multiples of ``sigma``. In the MDL
savings the error enters in the data's own units (radians for joint angles), as the paper applies the
constants of its Table 2 to joint-angle data; with errors in units of sigma instead, an order-0 seed
whose RMS error nears sigma would cost more than it saves (1.1 rho/sigma > 1) and be dropped before it
could grow a direction, and no eigenspace of order >= 1 would survive (tried on the lab's postures).

Where the paper leaves room, the defaults are the readings that hold on real recordings (docs/taxonomy.md,
measured on the real iCub Grasp Dataset): growing enters another movement only where it explains all of
it, sigma takes the median of the joints' variances, an exhausted eigenspace tries one more direction,
unification gives a movement to one eigenspace, and no eigenspace grows beyond 2 dimensions. Each is a
parameter whose other value is the paper's reading.

The steps live in their own modules so that tests can pin each one: one eigenspace and its errors
(:mod:`~graspflow.taxonomy.subspaces`), growing (:mod:`~graspflow.taxonomy.growing`), datapoint reduction,
selection and unification (:mod:`~graspflow.taxonomy.selection`). :class:`MultipleEigenspaces` strings them
together behind scikit-learn's estimator contract.
"""

from __future__ import annotations

import warnings
from concurrent.futures import ThreadPoolExecutor
from contextlib import nullcontext
from numbers import Integral, Real
from typing import ClassVar

import numpy as np
from joblib import effective_n_jobs
from sklearn.base import BaseEstimator, ClusterMixin, TransformerMixin, _fit_context
from sklearn.exceptions import ConvergenceWarning
from sklearn.utils._param_validation import Interval, StrOptions
from sklearn.utils.validation import check_is_fitted, validate_data

from graspflow.errors import DataError
from graspflow.taxonomy.growing import OUTCOMES, grow, make_seeds, movement_index, posture_blocks
from graspflow.taxonomy.movement_search import movement_tree
from graspflow.taxonomy.selection import reduce_datapoints, select_eigenspaces, unify
from graspflow.taxonomy.subspaces import (
    SIGMA_NORMS,
    Eigenspace,
    Thresholds,
    covariance_sigma,
    errors_to_all,
    reconstruction_errors,
    refit,
    refit_all,
)

_POSITIVE = Interval(Real, 0, None, closed="neither")
_COUNT = Interval(Integral, 1, None, closed="left")


def _state(space: Eigenspace) -> bytes:
    """Everything that decides how an eigenspace grows on, as bytes."""
    parts = (space.members, space.held, space.total, space.scatter, space.mean, space.basis)
    return np.int64(space.dimension).tobytes() + b"".join(np.ascontiguousarray(p).tobytes() for p in parts)


def _grow_all(spaces: list[Eigenspace], pool, grow_one, max_steps: int | None) -> dict[str, int]:
    """Grow ``spaces`` (``grow_one(space, steps)``, on ``pool``'s threads) and count the outcomes.

    Seeds of one movement often take each other's postures in their first iteration (seed 0-3 takes 4-7,
    seed 4-7 takes 0-3): the spaces then hold the same members with the same sums, to the last bit, and grow
    on alike. So every space grows one iteration; of those whose state is then the same (bytes of members,
    held postures, sums, mean, basis and dimension), the first grows on and the others take its result."""
    counts = {o: 0 for o in OUTCOMES}

    def add(outcome):
        for o, c in outcome.items():
            counts[o] += c

    run = pool.map if pool else map
    for outcome in run(lambda s: grow_one(s, 1), spaces):
        add(outcome)
    if max_steps == 1:
        return counts
    first: dict[bytes, Eigenspace] = {}
    followers: list[tuple[Eigenspace, Eigenspace]] = []
    for space in spaces:
        if space.growing:
            lead = first.setdefault(_state(space), space)
            if lead is not space:
                followers.append((space, lead))
    leads = list(first.values())
    rest = None if max_steps is None else max_steps - 1
    ends = dict(zip(map(id, leads), run(lambda s: grow_one(s, rest), leads), strict=True))
    for space in leads:
        add(ends[id(space)])
    for space, lead in followers:
        add(ends[id(lead)])
        space.members, space.held, space.total, space.scatter = lead.members, lead.held, lead.total, lead.scatter
        space.dimension, space.rho, space.mean, space.basis = lead.dimension, lead.rho, lead.mean, lead.basis
        space.growing = lead.growing
    return counts


class MultipleEigenspaces(ClusterMixin, TransformerMixin, BaseEstimator):
    """Multiple Eigenspaces: a data-driven set of low-dimensional linear spaces, each with its own dimension.

    Parameters (defaults: the eigenspaces paper, Tables 2 and 3)
    ----------
    seed_scope : datapoints per seed (temporally adjacent postures of one movement).
    sigma : allowed error level; ``None`` uses ``sigma_scale * sqrt(||Cov(X)||)`` (Table 3).
    sigma_scale : 0.75 (Table 3).
    sigma_norm : the matrix norm in ||Cov(X)||: "median_variance" (default), the median of the joints'
        variances, robust to the few joints along which grasp types differ most; "mean_variance", the
        mean (trace / joints); "spectral" or "frobenius" (see :func:`~graspflow.taxonomy.subspaces.covariance_sigma`).
    delta_threshold : delta_th in units of sigma, 2.0.
    rho_upgrade : rho_th2 in units of sigma, 1.2 (a dimension upgrade is tried above it).
    rho_accept : rho_th1 in units of sigma, 1.0 (the upgrade is accepted below it).
    k3 : K3/K0, 1.1.
    k2 : K2/K0; ``None`` = 1 / n_features (1/24 for 24-joint postures, 3.3.2).
    max_cycles : safety bound on grow-reduce-select cycles.
    growth_iterations : growing iterations per cycle; ``None`` grows every eigenspace until it stops.
    unification : "movements" (default): at the final unification (3.3.3) a movement goes to one eigenspace
        as a whole; "postures": each posture goes to the eigenspace that reconstructs it best (the paper's
        reading). Without ``groups`` in ``fit`` postures are unified one by one.
    growth : "movements" (default): an eigenspace grows (3.1.2.1) into a movement it holds no posture of only
        where it explains that whole movement (every posture of it under delta_th); "postures": any
        posture under delta_th is a candidate (the paper's reading). Without ``groups`` in ``fit`` all
        postures are one movement and growth is not restricted.
    upgrade_exhausted : True (default): when no posture is under delta_th of an eigenspace, it tries one
        more direction (its members' next principal direction, accepted if rho stays under rho_th1) and
        grows on if that reaches a posture; False: growing stops there (3.1.2.1 as the paper has it).
    max_dimension : no dimension upgrade (3.1.2.1) beyond it, 2 by default (the eigenspaces paper finds "few 1-D or 2-D
        simple linear spaces"); ``None``: up to the number of joints, the paper's reading.
    tol : the cycle stops when at most ``tol * n_samples`` eigenspaces took a posture they had never held
        and the selection removed none (tol = 0: the paper's "no eigenspace can further be grown"; the
        last cycles before that only shuffle a few postures between order-0 eigenspaces).
    n_jobs : threads that grow eigenspaces in parallel (joblib's convention: None = 1, -1 = all cores);
        the result does not depend on it.

    Attributes
    ----------
    sigma_ : the sigma used. means_, bases_ (list of (d, n_features)), dimensions_, members_ (list of index
    arrays), labels_ (eigenspace per training posture, -1 for none), delta_ (each posture's error to the
    eigenspace it belongs to, NaN for none), n_cycles_, history_ (per cycle: eigenspaces before/after
    selection and how many grew).
    """

    def __init__(
        self,
        seed_scope: int = 4,
        sigma: float | None = None,
        sigma_scale: float = 0.75,
        sigma_norm: str = "median_variance",
        delta_threshold: float = 2.0,
        rho_upgrade: float = 1.2,
        rho_accept: float = 1.0,
        k3: float = 1.1,
        k2: float | None = None,
        max_cycles: int = 200,
        growth_iterations: int | None = None,
        tol: float = 1e-3,
        unification: str = "movements",
        growth: str = "movements",
        upgrade_exhausted: bool = True,
        max_dimension: int | None = 2,
        n_jobs: int | None = None,
    ):
        self.seed_scope = seed_scope
        self.sigma = sigma
        self.sigma_scale = sigma_scale
        self.sigma_norm = sigma_norm
        self.delta_threshold = delta_threshold
        self.rho_upgrade = rho_upgrade
        self.rho_accept = rho_accept
        self.k3 = k3
        self.k2 = k2
        self.max_cycles = max_cycles
        self.growth_iterations = growth_iterations
        self.tol = tol
        self.unification = unification
        self.growth = growth
        self.upgrade_exhausted = upgrade_exhausted
        self.max_dimension = max_dimension
        self.n_jobs = n_jobs

    _parameter_constraints: ClassVar[dict] = {
        **{key: [_POSITIVE] for key in ("sigma_scale", "delta_threshold", "rho_upgrade", "rho_accept", "k3")},
        "sigma": [_POSITIVE, None],
        "k2": [_POSITIVE, None],
        "sigma_norm": [StrOptions(set(SIGMA_NORMS))],
        "seed_scope": [_COUNT],
        "max_cycles": [_COUNT],
        "growth_iterations": [_COUNT, None],
        "tol": [Interval(Real, 0, None, closed="left")],
        "unification": [StrOptions({"postures", "movements"})],
        "growth": [StrOptions({"postures", "movements"})],
        "upgrade_exhausted": ["boolean"],
        "max_dimension": [_COUNT, None],
        "n_jobs": [Integral, None],
    }

    def thresholds(self, X: np.ndarray) -> Thresholds:
        sigma = covariance_sigma(X, self.sigma_scale, self.sigma_norm) if self.sigma is None else float(self.sigma)
        if not sigma > 0:
            raise DataError("Multiple Eigenspaces: sigma is zero, the postures do not vary")
        return Thresholds(
            sigma=sigma,
            delta=self.delta_threshold * sigma,
            rho_upgrade=self.rho_upgrade * sigma,
            rho_accept=self.rho_accept * sigma,
            k3=self.k3,
            k2=1.0 / X.shape[1] if self.k2 is None else float(self.k2),
            max_dimension=X.shape[1] if self.max_dimension is None else min(self.max_dimension, X.shape[1]),
        )

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None, groups=None):
        """Fit on postures ``X`` (n_samples, n_features); ``groups`` labels the movement of each row
        (rows of one movement consecutive and in time order) so that seeds never straddle two movements."""
        X = validate_data(self, X, dtype=np.float64, ensure_min_samples=2)
        movements = None if groups is None or self.unification == "postures" else np.asarray(groups)
        groups = np.zeros(len(X), dtype=np.int64) if groups is None else np.asarray(groups)
        if len(groups) != len(X):
            raise ValueError(f"groups has {len(groups)} entries for {len(X)} postures")
        limits = self.thresholds(X)
        blocks = posture_blocks(X)
        whole = movement_index(groups) if self.growth == "movements" else None
        # with more than one movement, candidates are searched movement by movement (the same candidates)
        tree = movement_tree(X, whole) if whole is not None and whole.count > 1 else None
        spaces = [refit(s, X) for s in make_seeds(groups, self.seed_scope)]
        history = []
        threads = effective_n_jobs(self.n_jobs)

        def grow_one(space: Eigenspace, steps: int | None) -> dict[str, int]:
            return grow(space, X, blocks, limits, steps, whole, self.upgrade_exhausted, tree)

        with ThreadPoolExecutor(threads) if threads > 1 else nullcontext() as pool:
            for _cycle in range(self.max_cycles):
                growing = [s for s in spaces if s.growing]
                counts = _grow_all(growing, pool, grow_one, self.growth_iterations)
                refit_all(growing, X)
                before = len(spaces)
                spaces = reduce_datapoints(spaces, X, limits, n_jobs=self.n_jobs)
                spaces = select_eigenspaces(spaces, X, limits)
                history.append(
                    {
                        "outcomes": {o: c for o, c in counts.items() if c},
                        "dimensions": np.bincount([s.dimension for s in spaces]).tolist(),
                        "spaces_before_selection": before,
                        "spaces_after_selection": len(spaces),
                    }
                )
                # Stop when (almost) no eigenspace took a posture it never held and the selection removed
                # none: a cycle that only re-grows postures lost in a reduction still lets the selection see
                # (and drop) eigenspaces that have become redundant. Each cycle adds postures or removes a
                # space, so the loop ends.
                grew = counts["accepted"] + counts["upgraded"]  # iterations that took a posture never held
                if grew <= self.tol * len(X) and before == len(spaces):
                    break
            else:
                warnings.warn(
                    f"Multiple Eigenspaces: eigenspaces still grew after max_cycles={self.max_cycles} cycles",
                    ConvergenceWarning,
                    stacklevel=2,
                )
        spaces = unify(spaces, X, limits, movements)
        self.sigma_ = limits.sigma
        self.thresholds_ = limits
        self.n_cycles_ = len(history)
        self.history_ = history
        self._set_spaces(spaces, X)
        return self

    def _set_spaces(self, spaces: list[Eigenspace], X: np.ndarray) -> None:
        self.means_ = [s.mean for s in spaces]
        self.bases_ = [s.basis for s in spaces]
        self.dimensions_ = np.array([s.dimension for s in spaces], dtype=np.int64)
        self.members_ = [s.members for s in spaces]
        self.rho_ = np.array([s.rho for s in spaces])
        self.labels_ = np.full(len(X), -1, dtype=np.int64)
        self.delta_ = np.full(len(X), np.nan)
        for j, space in enumerate(spaces):
            self.labels_[space.members] = j
            self.delta_[space.members] = reconstruction_errors(X, space, space.members)

    @property
    def n_eigenspaces_(self) -> int:
        check_is_fitted(self, "means_")
        return len(self.means_)

    def _spaces(self) -> list[Eigenspace]:
        return [
            Eigenspace(members=m, dimension=int(d), mean=mu, basis=b)
            for m, d, mu, b in zip(self.members_, self.dimensions_, self.means_, self.bases_, strict=True)
        ]

    def errors(self, X) -> np.ndarray:
        """delta of each posture to each eigenspace, (n_samples, n_eigenspaces)."""
        check_is_fitted(self, "means_")
        X = validate_data(self, X, dtype=np.float64, reset=False)
        if not self.means_:
            return np.empty((len(X), 0))
        return errors_to_all(X, self._spaces())

    def predict(self, X) -> np.ndarray:
        """The eigenspace that reconstructs each posture best; -1 where even the best error is >= delta_th."""
        delta = self.errors(X)
        if delta.shape[1] == 0:
            return np.full(len(delta), -1, dtype=np.int64)
        best = np.argmin(delta, axis=1)
        return np.where(delta[np.arange(len(delta)), best] < self.thresholds_.delta, best, -1)

    def transform(self, X) -> np.ndarray:
        """Coordinates of each posture in its predicted eigenspace, (n_samples, max dimension), NaN-padded."""
        X = np.asarray(X, dtype=np.float64)
        labels = self.predict(X)
        width = int(self.dimensions_.max()) if len(self.dimensions_) else 0
        out = np.full((len(X), width), np.nan)
        for j in np.unique(labels[labels >= 0]):
            rows = labels == j
            out[rows, : self.dimensions_[j]] = (X[rows] - self.means_[j]) @ self.bases_[j].T
        return out

    def inverse_transform(self, coordinates, labels) -> np.ndarray:
        """Postures at ``coordinates`` in eigenspaces ``labels`` (the reconstruction x-hat of Eq. 1)."""
        coordinates = np.atleast_2d(np.asarray(coordinates, dtype=float))
        labels = np.asarray(labels)
        out = np.empty((len(labels), self.n_features_in_))
        for i, j in enumerate(labels):
            d = self.dimensions_[j]
            out[i] = self.means_[j] + coordinates[i, :d] @ self.bases_[j]
        return out
