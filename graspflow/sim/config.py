"""The ``simulate:`` config section: which hands grasp which objects, how, and the trial's settings."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, PositiveFloat, PositiveInt, field_validator

from graspflow.config.types import ResolvedPath, StrictModel
from graspflow.robot.registry import known_hands
from graspflow.sim.objects import CATALOGUE, SEED_002_OBJECTS


class ObjectEntry(StrictModel):
    """An object of one's own, or new values for a catalogue object."""

    shape: Literal["box", "cylinder", "sphere", "capsule", "ellipsoid"]
    size: list[float] = Field(description="half sizes in metres (cylinder: radius, half height)")
    mass: float = Field(description="kg")
    friction: float = 0.8


class PullOptions(StrictModel):
    rate_n_per_s: PositiveFloat = 20.0
    max_force_n: PositiveFloat = Field(100.0, description="a grip that holds this gets it as its slip force")


class SimulateConfig(StrictModel):
    hands: list[str] = Field(["shadow", "allegro", "leap", "icub", "rbo3"], description="hands of the registry")
    objects: list[str] = Field(list(SEED_002_OBJECTS), description="catalogue names or names in `custom`")
    custom: dict[str, ObjectEntry] = Field({}, description="objects of one's own (or new values for one)")
    friction: float | None = Field(None, description="one friction for every object (None: each its own)")
    modes: list[Literal["enveloping", "policy"]] = Field(
        ["policy", "enveloping"], description="seed 002 Table I: preshape by the policy, or enveloping only"
    )
    policy_k: list[PositiveInt] = Field([3, 2, 1], description="primitives of the policies used as preshapes")
    policy_object: str = Field("cuboid", description="the object whose learned policy preshapes every grasp")
    clearance_m: PositiveFloat = Field(0.015, description="palm to object skin at the approach")
    force_scale: dict[str, PositiveFloat] = Field({}, description="hand -> the grade bands' scale (default 1)")
    pull: PullOptions = PullOptions()
    menagerie_root: ResolvedPath | None = Field(None, description="as map's (else map's, else $MENAGERIE_ROOT)")
    models: dict[str, ResolvedPath] = Field({}, description="hand -> a model file used instead of Menagerie's")

    @field_validator("hands")
    @classmethod
    def _known_hands(cls, hands: list[str]) -> list[str]:
        unknown = [h for h in hands if h not in known_hands()]
        if unknown:
            raise ValueError(f"unknown hand {unknown[0]!r} (known: {', '.join(known_hands())})")
        return hands

    @field_validator("friction")
    @classmethod
    def _friction(cls, friction: float | None) -> float | None:
        if friction is not None and not 0 < friction <= 2:
            raise ValueError(f"friction {friction} is outside (0, 2]")
        return friction

    def object_specs(self):
        """The objects to grasp, checked (unknown names, bad sizes, masses or frictions: ConfigError)."""
        from graspflow.errors import ConfigError
        from graspflow.sim.objects import checked
        from graspflow.sim.scene import ObjectSpec

        specs = []
        for name in self.objects:
            if name in self.custom:
                entry = self.custom[name]
                spec = ObjectSpec(name, entry.shape, tuple(entry.size), entry.mass, entry.friction)
            elif name in CATALOGUE:
                spec = CATALOGUE[name]
            else:
                known = ", ".join([*CATALOGUE, *self.custom])
                raise ConfigError(f"simulate: unknown object {name!r} (known: {known})")
            if self.friction is not None:
                spec = ObjectSpec(spec.name, spec.shape, spec.size, spec.mass, self.friction)
            specs.append(checked(spec))
        return specs
