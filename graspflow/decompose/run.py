"""The decompose stage's work: postures -> synergies per method; demonstrations -> temporal synergies;
multimodal samples -> the multimodal paper's Tables 1 and 2."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from graspflow.decompose import multimodal as mm
from graspflow.decompose.config import DecomposeConfig, MultimodalConfig, TemporalConfig
from graspflow.decompose.synergies import (
    Synergies,
    ica_synergies,
    kmeans_prototypes,
    nmf_synergies,
    pca_synergies,
)
from graspflow.decompose.temporal import merge_demonstrations, preprocess, rmse_by_primitives
from graspflow.errors import InputError
from graspflow.hand.joint_sets import known_limits
from graspflow.hand.joints import CONTACTPOSE23, GABICCINI26
from graspflow.io.artifacts import Column, Table
from graspflow.postures import choose_joints, movement_postures, movement_window, restrict_to_sources

DECOMPOSE_TABLES = (
    "synergies",
    "pca_variance",
    "keypoint_synergies",
    "keypoint_pca_variance",
    "temporal_rmse",
    "temporal_policy",
    "temporal_milestones",
    "temporal_primitives",
    "temporal_modulation",
    "multimodal_table1",
    "multimodal_table2",
)


@dataclass
class DecomposeResult:
    tables: dict[str, Table] = field(default_factory=dict)
    summary: list[str] = field(default_factory=list)
    synergies: dict[str, Synergies] = field(default_factory=dict)
    joints: tuple[str, ...] = ()


def select_postures(angles: pd.DataFrame, trials: pd.DataFrame | None, cfg: DecomposeConfig):
    """The posture matrix the synergy methods see, its joints, and what the selection left out."""
    selection = cfg.postures
    notes = []
    angles = restrict_to_sources(angles, trials, selection.sources, "decompose")
    if trials is not None and "label" in trials.columns:
        keep = trials[~trials["label"].isin(selection.exclude_labels)][["subject", "session", "trial"]]
        angles = angles.merge(keep, on=["subject", "session", "trial"])
    if selection.source == "keypoint_angles":
        # The keypoint fit holds the thumb CMC rotation at its mean (the contactpose paper): it measures contactpose23.
        angles = angles.drop(columns=[c for c in angles.columns if c in GABICCINI26 and c not in CONTACTPOSE23])
    chosen = choose_joints(angles, selection.joints, "decompose")
    joints = chosen.joints
    if selection.selection == "all" or selection.source == "keypoint_angles":
        # ContactPose keypoint angles are one static posture per grasp already.
        values = angles[list(joints)].to_numpy(dtype=float)
        complete = np.isfinite(values).all(axis=1)
        X = values[complete]
        if (~complete).any():
            notes.append(f"{int((~complete).sum())} frame(s) with a missing joint left out")
    else:
        sample = movement_postures(
            angles,
            trials,
            joints,
            frames_per_movement=selection.frames_per_movement,
            exclude_labels=tuple(selection.exclude_labels),
            where="decompose",
        )
        postures = sample.frame
        if selection.selection == "final":
            postures = postures[postures["step"] == selection.frames_per_movement - 1]
        X = postures[list(joints)].to_numpy(dtype=float)
        if sample.too_short:
            notes.append(sample.describe_skipped(selection.frames_per_movement))
    if len(X) < 3:
        raise InputError(f"decompose: only {len(X)} postures to decompose")
    return X, chosen, notes


def _too_small(X: np.ndarray, cfg: DecomposeConfig) -> None:
    """One line if the joint set is too small for the configured components of a method."""
    n_joints = X.shape[1]
    needs_k = [m for m in cfg.methods if m in ("ica", "nmf", "nmfsc")]
    if needs_k and cfg.components > n_joints:
        raise InputError(
            f"decompose: {', '.join(needs_k)} with {cfg.components} components need at least "
            f"{cfg.components} joints; the postures have {n_joints}",
            hint=f"set decompose.components to at most {n_joints}",
        )


def posture_synergies(X: np.ndarray, joints: tuple[str, ...], cfg: DecomposeConfig, seed: int) -> DecomposeResult:
    """Every configured method on the postures X over ``joints``; the joint limits (ICA ranges, NMF's shift)
    are those of exactly these joints, and a joint without a known range is shifted by its smallest value."""
    _too_small(X, cfg)
    lower, upper = known_limits(joints)
    lower = np.where(np.isfinite(lower), lower, X.min(axis=0))
    result = DecomposeResult(joints=joints)
    for method in cfg.methods:
        k = cfg.components
        if method == "pca":
            syn = pca_synergies(X, max(k, min(X.shape)))  # all PCs: Fig. 2 needs the full cumulative curve
        elif method == "ica":
            syn = ica_synergies(X, k, lower, upper, seed)
        elif method == "nmf":
            syn = nmf_synergies(X, k, lower, seed)
        elif method == "nmfsc":
            syn = nmf_synergies(X, k, lower, seed, sparse=cfg.nmfsc_sparseness)
        else:
            syn = kmeans_prototypes(X, k, seed)
        result.synergies[method] = syn
        recon = syn.reconstruct(k if method == "pca" else None)
        rmse = float(np.rad2deg(np.sqrt(np.mean((recon - X) ** 2))))
        used = k if method == "pca" else len(syn.components)
        line = f"{method}: {used} components on {len(X)} postures, reconstruction RMSE {rmse:.2f} deg"
        if method == "pca":
            cum = syn.extra["cumulative_variance_ratio"]
            line += f"; PC1 {cum[0]:.0%}, PC1+2 {cum[1]:.0%} of the variance"
        if method == "ica":
            line += "; kurtosis " + ", ".join(f"{v:.1f}" for v in syn.extra["kurtosis"])
            if not syn.converged:
                line += (
                    "; FastICA did not converge: these postures do not identify independent components, and "
                    "the components found differ between machines"
                )
        if method == "nmfsc":
            line += "; sparseness " + ", ".join(f"{v:.3f}" for v in syn.extra["sparseness"])
        if method in ("nmf", "nmfsc") and not syn.converged:
            line += "; stopped at its iteration cap before its tolerance (the components are its last iterate)"
        result.summary.append(line)
    rows = []
    for method, syn in result.synergies.items():
        for c, vector in enumerate(syn.components):
            row = {"method": method, "component": c + 1, "coefficient_min": syn.coefficient_range[c, 0]}
            row["coefficient_max"] = syn.coefficient_range[c, 1]
            for key, values in syn.extra.items():
                row[key] = float(values[c])
            row.update(dict(zip(joints, vector, strict=True)))
            rows.append(row)
        rows.append(
            {"method": method, "component": 0, **dict(zip(joints, syn.mean, strict=True))}
        )  # component 0: the posture the components are added to
    frame = pd.DataFrame(rows)
    described = {
        "component": Column("", "1..k; 0 is the mean (or offset) posture the components are added to"),
        "coefficient_min": Column("", "smallest meaningful coefficient (PCA: -2 sd; ICA: joint limits)"),
        "coefficient_max": Column("", "largest meaningful coefficient"),
        "explained_variance_ratio": Column("", "PCA: fraction of the variance"),
        "kurtosis": Column("", "ICA: excess kurtosis of the source (the ranking)"),
        "sparseness": Column("", "NMF/NMF-SC: Hoyer sparseness of the component"),
        **{j: Column("rad", "component (or mean) in joint space") for j in joints},
    }
    joint_set = {"joints": list(joints)}
    result.tables["synergies"] = Table(
        frame, {k: v for k, v in described.items() if k in frame.columns}, extra=joint_set
    )
    if "pca" in result.synergies:
        syn = result.synergies["pca"]
        ratio = syn.extra["explained_variance_ratio"]
        result.tables["pca_variance"] = Table(
            pd.DataFrame(
                {
                    "component": np.arange(1, len(ratio) + 1),
                    "explained_variance_ratio": ratio,
                    "cumulative_variance_ratio": np.cumsum(ratio),
                    "rmse_with_k": [
                        float(np.sqrt(np.mean((syn.reconstruct(k) - X) ** 2))) for k in range(1, len(ratio) + 1)
                    ],
                }
            ),
            {"rmse_with_k": Column("rad", "RMS reconstruction error with the first k PCs")},
            extra=joint_set,
        )
    return result


def postural_synergies(angles: pd.DataFrame, trials: pd.DataFrame, cfg: DecomposeConfig, seed: int) -> DecomposeResult:
    """:func:`posture_synergies` of the selected postures, pooled or per subject (tables get a ``subject``
    column, ``all`` when pooled); the synergies kept for the figures are the first subject's."""
    groups = list(angles.groupby("subject", sort=True)) if cfg.postures.per_subject else [("all", angles)]
    parts = []
    for subject, group in groups:
        X, chosen, notes = select_postures(group, trials, cfg)
        part = posture_synergies(X, chosen.joints, cfg, seed)
        part.summary = [f"postures over {chosen.describe()}: {', '.join(chosen.joints)}", *notes, *part.summary]
        parts.append((str(subject), part))
    first = parts[0][1]
    if any(part.joints != first.joints for _, part in parts):
        raise InputError(
            "decompose: the subjects record different joints; set decompose.postures.joints to the ones they share"
        )
    result = DecomposeResult(synergies=first.synergies, joints=first.joints)
    for subject, part in parts:
        result.summary += [f"{subject}: {line}" if len(parts) > 1 else line for line in part.summary]
    for name, table in first.tables.items():
        frame = pd.concat(
            [part.tables[name].frame.assign(subject=subject) for subject, part in parts], ignore_index=True
        )
        result.tables[name] = Table(frame, table.columns, extra=table.extra)
    return result


def temporal_synergies(
    angles: pd.DataFrame,
    tactile: pd.DataFrame | None,
    cfg: TemporalConfig,
    seed: int,
    trials: pd.DataFrame | None = None,
) -> DecomposeResult:
    """The kinaesthetic paper per demonstration (RMSE by k) and merged per object (one preshaping policy each, as
    the kinaesthetic paper
    merges its eight demonstrations of the cuboid) for the subject ``cfg.subject``, on the joints it records."""
    demos = angles[angles["subject"] == cfg.subject]
    if demos.empty:
        subjects = ", ".join(sorted(map(str, angles["subject"].unique()))) or "none"
        raise InputError(
            f"decompose: temporal: no joint angles of subject {cfg.subject!r} (subjects: {subjects})",
            hint="set decompose.temporal.subject",
        )
    joints = choose_joints(demos, cfg.joints, "decompose: temporal").joints
    if cfg.primitives > len(joints):
        raise InputError(
            f"decompose: temporal: primitives {cfg.primitives} exceeds the {len(joints)} joints of {cfg.subject!r}"
        )
    result = DecomposeResult(joints=joints)
    matrices, objects, rmse_rows = [], [], []
    object_of = {}
    if trials is not None and "object" in trials.columns:
        mine = trials[trials["subject"] == cfg.subject]
        object_of = {(s, t): str(o) for s, t, o in zip(mine["session"], mine["trial"], mine["object"], strict=True)}
    contact_columns = [] if tactile is None else [c for c in tactile.columns if c.endswith("_contact")]
    trimmed = {"first to last contact": 0, "movement onset to hold": 0}
    for (session, trial), frame in demos.groupby(["session", "trial"], sort=True):
        frame = frame.sort_values("frame")
        contact = None
        if contact_columns:
            touch = tactile[(tactile.subject == cfg.subject) & (tactile.session == session) & (tactile.trial == trial)]
            touch = touch.sort_values("frame")
            if len(touch) == len(frame):
                contact = touch[contact_columns].to_numpy().max(axis=1) > cfg.contact_threshold
        degrees = np.rad2deg(frame[list(joints)].to_numpy(dtype=float))
        if contact is None:
            # No fingertip contact recorded (a glove): the grasp movement runs from its onset to the hold.
            times = frame["time_s"].to_numpy(dtype=float)
            steps = np.diff(times)
            rate = 1.0 / float(np.median(steps)) if len(steps) and np.all(np.isfinite(steps)) else 1.0
            window = movement_window(np.deg2rad(degrees), rate)
            degrees = degrees[window.onset : window.end + 1]
            trimmed["movement onset to hold"] += 1
        else:
            trimmed["first to last contact"] += 1
        J = preprocess(degrees, contact, cfg.savgol_order, cfg.savgol_frame)
        matrices.append(J)
        objects.append(object_of.get((session, trial), "all"))
        R = rmse_by_primitives(J)
        for k in range(R.shape[0]):
            for j, joint in enumerate(joints):
                rmse_rows.append(
                    {
                        "session": session,
                        "trial": trial,
                        "object": objects[-1],
                        "primitives": k + 1,
                        "joint": joint,
                        "rmse_deg": R[k, j],
                    }
                )
    rmse = pd.DataFrame(rmse_rows)
    scale = max(float(np.abs(J).max()) for J in matrices)  # normalised to the largest joint value of all trials
    rmse["rmse_percent"] = 100.0 * rmse["rmse_deg"] / scale
    worst = rmse.groupby("primitives")["rmse_percent"].max()
    result.summary.append(
        f"temporal ({cfg.subject}): {len(matrices)} demonstrations of {min(J.shape[1] for J in matrices)}-"
        f"{max(J.shape[1] for J in matrices)} samples; max RMSE "
        + ", ".join(f"{worst[k]:.1f} % with {k}" for k in (1, 2, 3) if k in worst)
        + " primitives (the kinaesthetic paper: 11.6 % with 2, 9.5 % with 3); trimmed "
        + ", ".join(f"{how} ({n})" for how, n in trimmed.items() if n)
    )
    t = np.linspace(0.0, 1.0, cfg.policy_samples)
    policies, milestone_frames, eigen_frames, modulation_frames = [], [], [], []
    for name in sorted(set(objects)):
        chosen = [M for M, o in zip(matrices, objects, strict=True) if o == name]
        policy, samples, owner = merge_demonstrations(chosen, cfg.primitives, joints, cfg.clusters, seed)
        frame = pd.DataFrame(np.deg2rad(policy.trajectory(t)), columns=list(joints))
        frame.insert(0, "t", t)
        frame.insert(0, "object", name)
        policies.append(frame)
        count, k = policy.milestones_v.shape
        milestones = pd.DataFrame(
            {
                "object": name,
                "primitive": np.repeat(np.arange(1, k + 1), count),
                "t": policy.milestones_t.T.ravel(),
                "v": policy.milestones_v.T.ravel(),
            }
        )
        milestone_frames.append(milestones)
        eigen = pd.DataFrame(policy.eigenpostures.T, columns=list(joints))
        eigen.insert(0, "significance", policy.significance)
        eigen.insert(0, "primitive", np.arange(1, len(policy.significance) + 1))
        eigen.insert(0, "object", name)
        eigen_frames.append(eigen)
        modulation = pd.DataFrame(samples[:, 1:], columns=[f"v{i + 1}" for i in range(k)])
        modulation.insert(0, "t", samples[:, 0])
        modulation.insert(0, "demonstration", owner.astype(np.int64))
        modulation.insert(0, "object", name)
        modulation_frames.append(modulation)
    policy_frame = pd.concat(policies, ignore_index=True)
    joint_set = {"joints": list(joints)}
    milestones = pd.concat(milestone_frames, ignore_index=True)
    eigen = pd.concat(eigen_frames, ignore_index=True)
    result.summary.append(f"temporal ({cfg.subject}): a preshaping policy for each of {len(policies)} objects")
    result.tables.update(
        {
            "temporal_rmse": Table(
                rmse,
                {
                    "rmse_deg": Column(
                        "deg", "the kinaesthetic paper's Eq. 2 for this joint, demonstration and number of primitives"
                    ),
                    "rmse_percent": Column("%", "rmse_deg over the largest joint value of all demonstrations"),
                },
            ),
            "temporal_policy": Table(
                policy_frame,
                {
                    "t": Column("", "normalised time of the preshaping policy (0 start, 1 end)"),
                    **{j: Column("rad") for j in joints},
                },
            ),
            "temporal_milestones": Table(
                milestones,
                {
                    "t": Column("", "normalised time of the K-Means milestone (plus the start and end)"),
                    "v": Column("", "temporal modulation of the primitive at the milestone"),
                },
            ),
            "temporal_primitives": Table(eigen, {"significance": Column("deg", "singular value of the primitive")}),
            "temporal_modulation": Table(
                pd.concat(modulation_frames, ignore_index=True),
                {
                    "demonstration": Column("", "index of the demonstration among the object's, in trial order"),
                    "t": Column("", "normalised time of the sample"),
                    **{f"v{i + 1}": Column("", f"temporal modulation of primitive {i + 1}") for i in range(k)},
                },
            ),
        }
    )
    for name in [n for n in result.tables if n.startswith("temporal_")]:
        result.tables[name] = Table(result.tables[name].frame, result.tables[name].columns, extra=joint_set)
    return result


def multimodal_tables(
    frame: pd.DataFrame, shapes: dict, cfg: MultimodalConfig, seed: int, progress, executor=None
) -> DecomposeResult:
    train = (frame["split"] == "train").to_numpy()
    data = mm.stack_modalities(frame, shapes, cfg.weights, train)
    table1, table2 = mm.sweep(
        data,
        tuple(cfg.methods),
        tuple(cfg.components),
        predict_components=tuple(cfg.predict_components),
        seed=seed,
        max_iter=cfg.max_iter,
        tol=cfg.tol,
        sparseness=cfg.sparseness,
        executor=executor,
        progress=progress,
    )
    for split in ("train", "test"):
        paper = []
        for _, row in table1.iterrows():
            values = mm.PAPER_TABLE1[split].get(row["method"])
            column = (
                mm.PAPER_TABLE1_COMPONENTS.index(row["components"])
                if row["components"] in mm.PAPER_TABLE1_COMPONENTS
                else None
            )
            paper.append(values[column] / 1000.0 if values is not None and column is not None else np.nan)
        table1[f"paper_nmse_{split}"] = paper
    result = DecomposeResult()
    result.tables["multimodal_table1"] = Table(
        table1,
        {
            "nmse_train": Column(
                "", "the multimodal paper's Eq. 1 on the training objects (encodings from all modalities)"
            ),
            "nmse_test": Column("", "the multimodal paper's Eq. 1 on the held-out objects"),
            "paper_nmse_train": Column("", "the multimodal paper's Table 1a (its cups, its split)"),
            "paper_nmse_test": Column("", "the multimodal paper's Table 1b"),
        },
    )
    if len(table2):
        # The multimodal paper's Table 2 beside ours: (AM, MM, E_m, E_t) at 150 and 250 components.
        for split in ("train", "test"):
            for offset, name in enumerate(("nmse_all", "nmse_measured", "contact_error_px", "fingertip_error_mm")):
                paper = []
                for _, row in table2.iterrows():
                    values = mm.PAPER_TABLE2[split].get(row["method"])
                    column = {"150": 0, "250": 1}.get(row["components"])
                    scale = 1000.0 if name.startswith("nmse") else 1.0
                    found = values is not None and column is not None
                    paper.append(values[2 * offset + column] / scale if found else np.nan)
                table2[f"paper_{name}_{split}"] = paper
        result.tables["multimodal_table2"] = Table(
            table2,
            {
                "nmse_all_train": Column("", "all modalities reconstructed from the measured ones (Table 2a)"),
                "nmse_measured_train": Column("", "measured modalities only (Table 2b)"),
                "contact_error_px_train": Column("px", "mean distance of contact-area centroids (Table 2c, E_m)"),
                "fingertip_error_mm_train": Column("mm", "mean fingertip marker error (Table 2d, E_t)"),
            },
        )
    best = table1.loc[table1["nmse_test"].idxmin()]
    result.summary.append(
        f"multimodal: {int(train.sum())} training / {int((~train).sum())} test samples of "
        f"{frame.loc[train, 'object'].nunique()} / {frame.loc[~train, 'object'].nunique()} objects, "
        f"{data.X.shape[1]} features; lowest test NMSE {best['nmse_test'] * 1000:.1f}e-3 "
        f"({best['method']}, {best['components']} components)"
    )
    return result
