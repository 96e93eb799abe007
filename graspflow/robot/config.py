"""The robot hands a section works with and where their MuJoCo models come from (map and simulate share it)."""

from __future__ import annotations

from pydantic import Field, field_validator

from graspflow.config.types import ResolvedPath, StrictModel
from graspflow.robot.registry import known_hands


class RobotHands(StrictModel):
    """Hands of the registry by name; each hand's model from ``models``, else a Menagerie checkout, else the
    mujoco-menagerie package."""

    hands: list[str] = Field(["shadow", "allegro", "leap", "icub", "rbo3"], description="hands of the registry")
    menagerie_root: ResolvedPath | None = Field(
        None,
        description="a Menagerie checkout (simulate without one: map's; else $MENAGERIE_ROOT, else the "
        "mujoco-menagerie package)",
    )
    models: dict[str, ResolvedPath] = Field({}, description="hand -> a model file used instead of Menagerie's")

    @field_validator("hands")
    @classmethod
    def _known_hands(cls, hands: list[str]) -> list[str]:
        known = known_hands()
        unknown = [h for h in hands if h not in known]
        if unknown:
            raise ValueError(f"unknown hand {unknown[0]!r} (known: {', '.join(known)})")
        if not hands:
            raise ValueError("name at least one hand")
        return hands
