"""The ``ingest:`` config section: a list of sources, each selected by ``kind``."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, PositiveFloat, model_validator

from graspflow.config.types import ExistingFile, ExistingPath, StrictModel


# --- trial segmentation ---------------------------------------------------------------------------
class WholeFile(StrictModel):
    """The whole recording is one trial."""

    kind: Literal["whole"] = "whole"


class FixedIntervals(StrictModel):
    """Consecutive intervals of equal length, e.g. the 12 s protocol of seed 000 (section 2)."""

    kind: Literal["fixed"]
    interval_s: PositiveFloat
    start_s: float = Field(0.0, ge=0.0, description="time of the first interval's start")
    count: int | None = Field(None, gt=0, description="number of intervals; default: as many as fit")
    objects: list[str] | None = Field(None, description="object of each interval, in order")
    labels: list[str] | None = Field(None, description="grasp label of each interval, in order")

    @model_validator(mode="after")
    def _lists_match_count(self) -> FixedIntervals:
        for name in ("objects", "labels"):
            values = getattr(self, name)
            if values is not None and self.count is not None and len(values) != self.count:
                raise ValueError(f"{name} has {len(values)} entries but count is {self.count}")
        return self


class TrialsTable(StrictModel):
    """A CSV with columns ``start_s, end_s`` and optionally ``trial, object, intent, label``."""

    kind: Literal["table"]
    path: ExistingFile


SEGMENTATION_KINDS = ("whole", "fixed", "table")
Segmentation = Annotated[WholeFile | FixedIntervals | TrialsTable, Field(discriminator="kind")]

Units = Literal["mm", "m"]
AngleUnits = Literal["deg", "rad"]


# --- sources ---------------------------------------------------------------------------------------
class _Source(StrictModel):
    name: str | None = Field(None, description="label of this source in logs; default: file name")
    path: ExistingPath
    subject: str | None = Field(None, description="subject id; default from the file where it has one")
    session: int = Field(1, ge=0)
    object: str | None = None
    intent: str | None = None
    label: str | None = None


class _TimeSeriesSource(_Source):
    segmentation: Segmentation = WholeFile()


class C3DSource(_TimeSeriesSource):
    kind: Literal["c3d"]
    markers: list[str] | None = Field(None, description="markers to keep; default: all")
    units: Literal["auto", "mm", "m"] = Field("auto", description="auto: from POINT:UNITS")


class QualisysTSVSource(_TimeSeriesSource):
    kind: Literal["qualisys_tsv"]
    markers: list[str] | None = None
    units: Literal["auto", "mm", "m"] = Field("auto", description="auto: mm, as Qualisys exports")


class CSVMarkerSource(_TimeSeriesSource):
    """Generic marker CSV: either ``columns`` (marker -> its x, y, z columns) or ``markers`` + ``pattern``."""

    kind: Literal["csv_markers"]
    units: Units
    columns: dict[str, tuple[str, str, str]] | None = None
    markers: list[str] | None = None
    pattern: str = Field("{marker}_{axis}", description="column name of one coordinate")
    axes: tuple[str, str, str] = ("x", "y", "z")
    time_column: str | None = None
    rate_hz: PositiveFloat | None = None
    delimiter: str = ","

    @model_validator(mode="after")
    def _layout(self) -> CSVMarkerSource:
        if (self.columns is None) == (self.markers is None):
            raise ValueError("give exactly one of 'columns' (marker: [x, y, z]) or 'markers' (with 'pattern')")
        if (self.time_column is None) == (self.rate_hz is None):
            raise ValueError("give exactly one of 'time_column' and 'rate_hz'")
        if self.markers is not None and "{marker}" not in self.pattern:
            raise ValueError("pattern must contain {marker} (and usually {axis})")
        return self


class ContactPoseSource(_Source):
    """ContactPose ``annotations.json`` files: one file, or a folder searched recursively."""

    kind: Literal["contactpose"]
    index: ExistingFile | None = Field(None, description="datapoints.json: which grasps exist")
    hands: tuple[Literal["left", "right"], ...] = ("left", "right")


class JointAnglesSource(_TimeSeriesSource):
    """Joint-angle tables (CSV, Parquet, MATLAB .mat): data gloves, other labs' fitted angles."""

    kind: Literal["joint_angles"]
    units: AngleUnits
    columns: dict[str, str] | list[str] = Field(
        description="source column -> graspflow joint name (CSV/Parquet), or joint names in column order (.mat)"
    )
    variable: str | None = Field(None, description=".mat: the variable holding the frames x joints array")
    time_column: str | None = None
    rate_hz: PositiveFloat | None = None
    subject_column: str | None = None
    trial_column: str | None = None
    object_column: str | None = None
    label_column: str | None = None

    @model_validator(mode="after")
    def _layout(self) -> JointAnglesSource:
        suffix = self.path.suffix.lower()
        if suffix == ".mat":
            if self.variable is None:
                raise ValueError("a .mat source needs 'variable' (the name of the frames x joints array)")
            if not isinstance(self.columns, list):
                raise ValueError("a .mat source needs 'columns' as a list of joint names in column order")
            if self.time_column or self.subject_column or self.trial_column:
                raise ValueError("a .mat source has no named columns: use rate_hz and one source per trial")
        elif suffix in (".csv", ".parquet", ".pq"):
            if not isinstance(self.columns, dict):
                raise ValueError("a CSV/Parquet source needs 'columns' as a map source column -> joint name")
        else:
            raise ValueError(f"unsupported joint-angle file type {suffix!r} (expected .csv, .parquet or .mat)")
        if self.time_column is not None and self.rate_hz is not None:
            raise ValueError("give at most one of 'time_column' and 'rate_hz'")
        return self


class ICubGraspSource(_Source):
    """iCub Grasp Dataset text files (Soh et al. 2012): one file, or a folder of ``<object>_<n>.txt``."""

    kind: Literal["icub_grasp"]
    objects: list[str] | None = Field(None, description="object classes to keep; default: all")
    rate_hz: PositiveFloat | None = Field(None, description="sampling rate; the dataset does not state one")


Source = Annotated[
    C3DSource | QualisysTSVSource | CSVMarkerSource | ContactPoseSource | JointAnglesSource | ICubGraspSource,
    Field(discriminator="kind"),
]
SOURCE_KINDS = ("c3d", "qualisys_tsv", "csv_markers", "contactpose", "joint_angles", "icub_grasp")


class IngestConfig(StrictModel):
    sources: list[Source] = Field(min_length=1)

    @model_validator(mode="after")
    def _unique_names(self) -> IngestConfig:
        names = [s.name for s in self.sources if s.name]
        dupes = sorted({n for n in names if names.count(n) > 1})
        if dupes:
            raise ValueError(f"source names must be unique, repeated: {', '.join(dupes)}")
        return self
