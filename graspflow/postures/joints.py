"""Which joints a posture analysis uses: the joints the recordings actually have.

A source records a joint set (a glove's 18 sensors, a fitted hand's 26 DoFs, the iCub's 9 encoders). A joint
that a trial's source does not record is absent from that trial (NaN in every frame), never zero. An analysis
uses ``all`` the joints recorded in every trial it sees, the ``inner`` hand joints among them (no wrist), or
an explicit list; every threshold it derives from the data (sigma, K2, joint limits) then counts exactly
these joints.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import pandas as pd

from graspflow.errors import InputError
from graspflow.hand.joints import INNER_HAND_JOINTS, all_known_joints

JointChoice = Literal["all", "inner"] | list[str]
TRIAL_KEYS = ["subject", "session", "trial"]


@dataclass(frozen=True)
class ChosenJoints:
    joints: tuple[str, ...]
    left_out: tuple[str, ...]  # joints some trials record and others do not

    def describe(self) -> str:
        text = f"{len(self.joints)} joints"
        if self.left_out:
            text += f" (left out, not recorded in every trial: {', '.join(self.left_out)})"
        return text


def recorded_joints(angles: pd.DataFrame) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """Known joint columns with a value in every trial, and those with values in some trials only, in the
    table's column order (the order its sources list them: an iCub's encoders in file order)."""
    names = set(all_known_joints())
    known = [c for c in angles.columns if c in names]
    if not known:
        return (), ()
    keys = [k for k in TRIAL_KEYS if k in angles.columns]
    present = angles[known].notna()
    if keys:
        present = present.groupby([angles[k] for k in keys], sort=False).any()
    everywhere = present.all(axis=0)
    somewhere = present.any(axis=0)
    return (
        tuple(j for j in known if everywhere[j]),
        tuple(j for j in known if somewhere[j] and not everywhere[j]),
    )


def choose_joints(angles: pd.DataFrame, choice: JointChoice, where: str, minimum: int = 2) -> ChosenJoints:
    """The joints an analysis named ``where`` (e.g. ``decompose``) uses; one InputError naming every
    chosen joint the data lacks, or saying how few joints there are."""
    recorded, partial = recorded_joints(angles)
    if choice == "all":
        chosen, left_out = recorded, partial
    elif choice == "inner":
        chosen = tuple(j for j in recorded if j in INNER_HAND_JOINTS)
        left_out = tuple(j for j in partial if j in INNER_HAND_JOINTS)
    else:
        missing = [j for j in choice if j not in recorded]
        if missing:
            have = ", ".join(recorded) or "none"
            raise InputError(
                f"{where}: joint(s) {', '.join(missing)} are not recorded in every trial (recorded: {have})",
                hint=f"set {where}'s joints to a subset of the recorded joints, or to all",
            )
        chosen, left_out = tuple(choice), ()
    if len(chosen) < minimum:
        have = ", ".join(chosen) or "none"
        some = f"; recorded in some trials only: {', '.join(left_out)}" if left_out else ""
        raise InputError(
            f"{where}: {len(chosen)} joint(s) recorded in every trial ({have}){some}; at least {minimum} are needed",
            hint="choose the sources of one joint set (sources: [...])" if left_out else None,
        )
    return ChosenJoints(chosen, left_out)


def restrict_to_sources(
    angles: pd.DataFrame, trials: pd.DataFrame | None, sources: list[str] | None, where: str
) -> pd.DataFrame:
    """The rows of ``angles`` whose trials came from the named ingest sources (all rows for ``None``)."""
    if sources is None:
        return angles
    if trials is None or "source" not in trials.columns:
        raise InputError(f"{where}: sources are chosen but the trials table has no 'source' column")
    known = set(trials["source"].dropna().astype(str))
    unknown = [s for s in sources if s not in known]
    if unknown:
        raise InputError(
            f"{where}: no ingest source named {', '.join(unknown)} (sources: {', '.join(sorted(known)) or 'none'})"
        )
    keep = trials[trials["source"].isin(sources)][TRIAL_KEYS]
    return angles.merge(keep, on=TRIAL_KEYS)
