"""The ``ingest:`` config section: a list of sources, each selected by ``kind``."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, PositiveFloat, model_validator

from graspflow.config.types import ResolvedPath, StrictModel


# --- trial segmentation ---------------------------------------------------------------------------
class WholeFile(StrictModel):
    """The whole recording is one trial."""

    kind: Literal["whole"] = "whole"


class FixedIntervals(StrictModel):
    """Consecutive intervals of equal length, e.g. the 12 s protocol of the eigenspaces paper (section 2)."""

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
    path: ResolvedPath


SEGMENTATION_KINDS = ("whole", "fixed", "table")
Segmentation = Annotated[WholeFile | FixedIntervals | TrialsTable, Field(discriminator="kind")]

Units = Literal["mm", "m"]
AngleUnits = Literal["deg", "rad"]


# --- sources ---------------------------------------------------------------------------------------
class _Source(StrictModel):
    name: str | None = Field(None, description="label of this source in logs; default: file name")
    path: ResolvedPath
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
    index: ResolvedPath | None = Field(None, description="datapoints.json: which grasps exist")
    hands: tuple[Literal["left", "right"], ...] = ("left", "right")


AngleFormat = Literal["auto", "csv", "text", "parquet", "mat", "npz", "mot", "bvh"]
ANGLE_FORMATS_BY_SUFFIX = {
    ".csv": "csv",
    ".tsv": "text",
    ".txt": "text",
    ".dat": "text",
    ".log": "text",
    ".parquet": "parquet",
    ".pq": "parquet",
    ".mat": "mat",
    ".npz": "npz",
    ".mot": "mot",
    ".sto": "mot",
    ".bvh": "bvh",
}
ArrayAxis = Literal["frame", "joint", "subject", "trial"]
ColumnKey = int | str  # a column name, or its 0-based index in a file without a header


class GapSettings(StrictModel):
    """What ingest does with NaN samples of a recorded joint (glove dropouts)."""

    max_frames: int = Field(12, ge=0, description="gaps of up to this many frames are interpolated linearly")
    longer: Literal["split", "drop"] = Field(
        "split", description="longer gaps (and gaps at a trial's ends): split the trial there, or drop the frames"
    )


class JointAnglesSource(_TimeSeriesSource):
    """Joint angles, or raw glove sensor values with a calibration, from tables (CSV, delimited text with or
    without a header, Parquet, OpenSim .mot/.sto), arrays (MATLAB .mat of any version, .npz) or BVH."""

    kind: Literal["joint_angles"]
    format: AngleFormat = Field("auto", description="auto: from the file suffix")
    units: AngleUnits | None = Field(
        None, description="units of the angles (after scale/offset or calibration); .mot: its header; .bvh: deg"
    )
    columns: dict[ColumnKey, str] | list[str] | None = Field(
        None,
        description="source column (name, index, BVH '<joint>.<channel>', or index along the joint axis) -> "
        "graspflow joint name; or joint names in column order",
    )
    sensors: dict[ColumnKey, str] | list[str] | None = Field(
        None, description="like columns, but naming raw sensors that the calibration table turns into joints"
    )
    calibration: ResolvedPath | None = Field(None, description="table: subject, joint, sensor, gain, offset")
    scale: dict[str, float] = Field({}, description="joint -> factor: angle = scale * value + offset")
    offset: dict[str, float] = Field({}, description="joint -> offset added after scale (source units)")
    header: bool = Field(True, description="text tables: the first row names the columns")
    delimiter: str | None = Field(None, description="text tables; default: comma (.csv), tab (.tsv), whitespace")
    variable: str | None = Field(None, description=".mat/.npz: the array (dotted path into MATLAB structs)")
    field: str | None = Field(None, description="struct array: the field holding each trial's angles")
    axes: list[ArrayAxis] = Field(["frame", "joint"], description="arrays: the meaning of each dimension")
    subjects: list[str] | None = Field(None, description="arrays: subject ids along the subject axis")
    subject_field: str | None = Field(None, description="struct array: the field naming each trial's subject")
    object_field: str | None = Field(None, description="struct array: the field naming each trial's object")
    label_field: str | None = Field(None, description="struct array: the field naming each trial's grasp")
    time_column: ColumnKey | None = None
    rate_hz: PositiveFloat | None = None
    subject_column: ColumnKey | None = None
    trial_column: ColumnKey | None = None
    object_column: ColumnKey | None = None
    label_column: ColumnKey | None = None
    gaps: GapSettings = GapSettings()

    @property
    def resolved_format(self) -> str:
        if self.format != "auto":
            return self.format
        return ANGLE_FORMATS_BY_SUFFIX.get(self.path.suffix.lower(), "unknown")

    @property
    def mapping(self) -> dict[ColumnKey, str] | list[str]:
        return self.columns if self.columns is not None else self.sensors

    @model_validator(mode="after")
    def _layout(self) -> JointAnglesSource:
        fmt = self.resolved_format
        if fmt == "unknown":
            known = ", ".join(sorted(ANGLE_FORMATS_BY_SUFFIX))
            raise ValueError(f"unknown joint-angle file type {self.path.suffix!r} (known: {known}; or set format)")
        if (self.columns is None) == (self.sensors is None):
            raise ValueError("give exactly one of 'columns' (angles) and 'sensors' (raw values with a calibration)")
        if (self.sensors is None) != (self.calibration is None):
            raise ValueError("'sensors' and 'calibration' go together: the calibration turns sensors into joints")
        if self.units is None and fmt not in ("mot", "bvh"):
            raise ValueError("units (deg or rad) are required for this format")
        if fmt == "bvh" and self.units == "rad":
            raise ValueError("BVH rotation channels are degrees by definition: remove units or set deg")
        table_columns = ("time_column", "subject_column", "trial_column", "object_column", "label_column")
        array_fields = ("variable", "field", "subjects", "subject_field", "object_field", "label_field")
        if fmt in ("mat", "npz"):
            if self.variable is None:
                raise ValueError(f"a .{fmt} source needs 'variable' (the name of the array)")
            used = [c for c in table_columns if getattr(self, c) is not None]
            if used:
                raise ValueError(
                    f"a .{fmt} source has no named columns ({', '.join(used)}): use axes, rate_hz and the *_field keys"
                )
            from graspflow.io.arrays import check_axes

            check_axes(self.axes)
            if isinstance(self.mapping, dict) and not all(isinstance(k, int) for k in self.mapping):
                raise ValueError("array columns are indices along the joint axis (0, 1, ...) or a list of names")
            if self.subjects is not None and "subject" not in self.axes:
                raise ValueError("'subjects' names the subject axis, but axes has none")
        else:
            used = [c for c in array_fields if getattr(self, c) is not None]
            if used:
                raise ValueError(f"{', '.join(used)}: only for .mat/.npz arrays")
            if self.axes != ["frame", "joint"]:
                raise ValueError("axes: only for .mat/.npz arrays")
            if not isinstance(self.mapping, dict):
                raise ValueError("a table source maps its columns: {source column: joint name}")
        if fmt in ("csv", "text", "parquet") and self.header:
            numbered = [k for k in self.mapping if isinstance(k, int)]
            if numbered:
                raise ValueError(f"column indices {numbered} need header: false (a file with a header names them)")
        if self.time_column is not None and self.rate_hz is not None:
            raise ValueError("give at most one of 'time_column' and 'rate_hz'")
        return self


class TRCSource(_TimeSeriesSource):
    """OpenSim ``.trc`` marker trajectories."""

    kind: Literal["trc"]
    markers: list[str] | None = None
    units: Literal["auto", "mm", "m"] = Field("auto", description="auto: the file's Units field")


class ICubGraspSource(_Source):
    """iCub Grasp Dataset text files (Soh et al. 2012): one file, or a folder of ``<object>_<n>.txt``."""

    kind: Literal["icub_grasp"]
    objects: list[str] | None = Field(None, description="object classes to keep; default: all")
    rate_hz: PositiveFloat | None = Field(None, description="sampling rate; the dataset does not state one")


Source = Annotated[
    C3DSource
    | QualisysTSVSource
    | CSVMarkerSource
    | TRCSource
    | ContactPoseSource
    | JointAnglesSource
    | ICubGraspSource,
    Field(discriminator="kind"),
]
SOURCE_KINDS = ("c3d", "qualisys_tsv", "csv_markers", "trc", "contactpose", "joint_angles", "icub_grasp")


class IngestConfig(StrictModel):
    sources: list[Source] = Field(min_length=1)

    @model_validator(mode="after")
    def _unique_names(self) -> IngestConfig:
        names = [s.name for s in self.sources if s.name]
        dupes = sorted({n for n in names if names.count(n) > 1})
        if dupes:
            raise ValueError(f"source names must be unique, repeated: {', '.join(dupes)}")
        return self
