"""The pipeline's stages in order. Stages of the design not built yet are named but have no spec."""

from __future__ import annotations

from stages import decompose, fit, ingest, taxonomy
from stages.common import StageSpec

ORDER: tuple[str, ...] = ("ingest", "fit", "decompose", "taxonomy", "map", "simulate")
BUILT: dict[str, StageSpec] = {spec.name: spec for spec in (ingest.STAGE, fit.STAGE, decompose.STAGE, taxonomy.STAGE)}
