"""The ``fit:`` config section."""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field, PositiveFloat, PositiveInt, model_validator

from graspflow.config.executors import Executor, JoblibExecutor
from graspflow.config.types import StrictModel


class CalibrationSettings(StrictModel):
    """Per-subject calibration by robust least squares, used by the calibration as they are."""

    frames: int = Field(90, ge=5, description="calibration frames per subject")
    soft_tissue: bool = Field(True, description="estimate soft-tissue coefficients (off: ablation)")
    max_nfev: PositiveInt = Field(1000, description="evaluations of the misfits per solve, at most")
    tolerance: PositiveFloat = Field(
        1e-12,
        description="a solve ends when a step lowers its cost by less than this fraction: near its minimum the "
        "calibration converges slowly, and stopped at 1e-6 two BLAS kernels' calibrations differ by 0.05 mm",
    )
    offset_prior_mm: tuple[PositiveFloat, PositiveFloat, PositiveFloat] = Field(
        (5.0, 1.5, 1.5), description="prior sd of marker offsets along / across / above the bone"
    )
    length_prior: PositiveFloat = Field(0.15, description="prior sd of bone lengths, fraction of nominal")
    marker_sd_mm: PositiveFloat = Field(1.0, description="marker noise the calibration's least squares assume")
    soft_tissue_prior_mm: PositiveFloat = Field(6.0, description="prior sd of the soft-tissue coefficients")
    max_hidden_markers: int = Field(2, ge=0, description="calibration frames may miss this many non-rigid markers")
    frame_selection: Literal["spread", "informative"] = Field(
        "informative",
        description="spread: farthest-point over the range of motion; informative: greedy D-optimal on the "
        "calibration's unknowns from a spread pool of candidate_pool frames",
    )
    candidate_pool: int = Field(300, ge=5, description="frames the informative selection chooses from")
    reference_sd_deg: PositiveFloat = Field(1.5, description="how close to zero the reference frames' angles are")


class CouplingPrior(StrictModel):
    """A soft prior DIP = ratio x PIP on the fingers, where the markers hardly tell the two apart."""

    ratio: PositiveFloat = Field(2.0 / 3.0, description="DIP over PIP flexion (Rijpkema and Girard 1991: 2/3)")
    sd_deg: PositiveFloat = Field(8.0, description="how far DIP may stray from ratio x PIP (deg)")
    digits: tuple[Literal["index", "middle", "ring", "little"], ...] = ("index", "middle", "ring", "little")


class FilterConfig(StrictModel):
    """The EKF's noise model and options, used by the filter as they are (SI units inside the filter)."""

    method: Literal["ekf", "ukf"] = Field("ekf", description="ukf: filterpy's UnscentedKalmanFilter, ~100x slower")
    marker_sd_mm: PositiveFloat = 1.5
    accel_sd_joint: PositiveFloat = Field(100.0, description="rad/s^2")
    accel_sd_position: PositiveFloat = Field(10.0, description="m/s^2")
    accel_sd_orientation: PositiveFloat = Field(200.0, description="rad/s^2")
    gate: PositiveFloat = Field(25.0, description="normalised innovation squared that counts as divergence")
    min_root_markers: int = Field(3, ge=0, description="fewer rigid palm/forearm markers: frame flagged")
    smoother: bool = Field(True, description="Rauch-Tung-Striebel smoother after the filter (off: filter only)")
    dip_pip_coupling: CouplingPrior | None = Field(
        None, description="soft DIP-PIP coupling prior in the EKF (null: none)"
    )
    initial_angle_sd: PositiveFloat = Field(0.05, description="rad, of the state at a (re)start")
    initial_velocity_sd: PositiveFloat = Field(1.0, description="rad/s (m/s for the palm), at a (re)start")

    @model_validator(mode="after")
    def _coupling_needs_the_ekf(self) -> FilterConfig:
        if self.method == "ukf" and self.dip_pip_coupling is not None:
            raise ValueError("dip_pip_coupling is a measurement row of the EKF; the ukf method has none")
        return self

    @property
    def marker_sd_m(self) -> float:
        return self.marker_sd_mm / 1000.0

    def accel_variance(self, free: np.ndarray) -> np.ndarray:
        """White-acceleration variance per free state coordinate: palm position, orientation, joints."""
        sd = [
            self.accel_sd_position if j < 3 else self.accel_sd_orientation if j < 6 else self.accel_sd_joint
            for j in free
        ]
        return np.array(sd) ** 2


class FitConfig(StrictModel):
    layout: str = Field("lab27", description="built-in marker layout name or path to a layout YAML")
    reference_label: str | None = Field(
        "reference_flat", description="trials with this label hold the zero posture; used by calibration"
    )
    max_trials: int | None = Field(None, ge=1, description="fit only the first N trials per subject (quick runs)")
    keypoints: bool = Field(True, description="also fit ingested hand keypoints (ContactPose) to contactpose23")
    calibration: CalibrationSettings = CalibrationSettings()
    filter: FilterConfig = FilterConfig()
    executor: Executor = JoblibExecutor()
