"""C3D marker files through ezc3d (https://github.com/pyomeca/ezc3d)."""

from __future__ import annotations

import multiprocessing
import tempfile
from pathlib import Path

import numpy as np

from graspflow.errors import InputError
from graspflow.io.artifacts import announce_read
from graspflow.io.c3d_layout import check_c3d_layout
from graspflow.io.markers import MarkerRecording, check_rate, check_time_stamps, to_metres


def read_c3d(path: str | Path, *, units: str = "auto") -> MarkerRecording:
    """Read the 3-D points of a C3D file in metres.

    Units come from ``POINT:UNITS`` unless ``units`` overrides them. A point with a negative residual
    (the C3D convention for "not reconstructed") or NaN coordinates becomes NaN.
    """
    path = Path(path)
    announce_read(path)
    expected = check_c3d_layout(path)
    content = _read_apart(path)
    labels = content["labels"]
    points = content["points"]  # (3, n_markers, n_frames)
    n_frames = points.shape[2]
    if n_frames == 0 or expected == 0:
        raise InputError(f"{path}: the C3D file has zero frames")
    # ezc3d rewrites the frame counts it returns to the frames it managed to read: compare with the header.
    if expected is not None and n_frames < expected:
        raise InputError(f"{path}: truncated C3D file: the header declares {expected} frames, {n_frames} are present")
    if len(labels) != points.shape[1]:
        raise InputError(f"{path}: {len(labels)} POINT:LABELS for {points.shape[1]} points")
    rate = check_rate(content["rate"], path, "POINT:RATE")
    declared = units if units != "auto" else _point_units(content["units"], path)
    xyz = np.transpose(points, (2, 1, 0)).copy()  # (n_frames, n_markers, 3)
    xyz[np.transpose(content["residuals"][0] < 0)] = np.nan  # residuals (1, n_markers, n_frames)
    time = (content["first_frame"] + np.arange(n_frames)) / rate
    check_time_stamps(time, path)
    return MarkerRecording(labels, to_metres(xyz, declared, path), time, rate, path)


def _read_apart(path: Path) -> dict:
    """What read_c3d needs of the file, read by ezc3d in a forked child process. ezc3d indexes parameters
    by the counts other parameters state (ANALOG:SCALE by ANALOG:USED, say): a file whose parameters
    disagree, as some writers' files do, kills the process that reads it. Here it kills the child, and
    the user gets one line. The child hands the arrays over as .npy files (a pipe would copy them twice)."""
    context = multiprocessing.get_context("fork")
    with tempfile.TemporaryDirectory(prefix="graspflow-c3d-") as folder:
        receiver, sender = context.Pipe(duplex=False)
        child = context.Process(target=_read_into, args=(path, Path(folder), sender), daemon=True)
        child.start()
        sender.close()
        try:
            kind, content = receiver.recv()
        except EOFError:  # the child died before it could answer
            kind, content = "crashed", None
        finally:
            receiver.close()
            child.join()
        if kind == "crashed":
            raise InputError(
                f"{path}: ezc3d crashed reading this C3D file (exit {child.exitcode}), as it does when the file's "
                "parameters contradict each other (ANALOG:USED channels but fewer ANALOG:SCALE values, say)",
                hint="re-export the file, or convert it with another C3D tool",
            )
        if kind == "error":
            raise InputError(f"{path}: not a C3D file or truncated ({content})")
        for name in ("points", "residuals"):
            content[name] = np.load(Path(folder) / f"{name}.npy")
    return content


def _read_into(path: Path, folder: Path, sender) -> None:
    """The child's side of :func:`_read_apart`."""
    import ezc3d

    try:
        c3d = ezc3d.c3d(str(path))
        point = c3d["parameters"]["POINT"]
        header = c3d["header"]["points"]
        units = point.get("UNITS", {}).get("value", [])
        np.save(folder / "points.npy", np.asarray(c3d["data"]["points"][:3], dtype=np.float64))  # not the ones
        np.save(folder / "residuals.npy", np.asarray(c3d["data"]["meta_points"]["residuals"]))
        facts = {
            "labels": tuple(str(label).strip() for label in point["LABELS"]["value"]),
            "rate": float(header["frame_rate"]),
            "first_frame": int(header["first_frame"]),
            "units": str(units[0]).strip() if len(units) else "",
        }
        sender.send(("ok", facts))
    except (RuntimeError, OSError, ValueError, KeyError) as exc:
        sender.send(("error", " ".join(str(exc).split()) or type(exc).__name__))
    finally:
        sender.close()


def _point_units(units: str, path: Path) -> str:
    if not units:
        raise InputError(f"{path}: the C3D file has no POINT:UNITS", hint="set units: mm or m for this source")
    return units


def write_c3d(path: str | Path, labels: list[str], positions_m: np.ndarray, rate_hz: float) -> None:
    """Write marker trajectories (n_frames, n_markers, 3 in metres, NaN = gap) as a C3D file in mm.

    Used by the virtual lab, so that the default data goes through the same reader as users' files.
    """
    import ezc3d

    positions_mm = np.asarray(positions_m, dtype=np.float64) * 1000.0
    n_frames, n_markers, _ = positions_mm.shape
    c3d = ezc3d.c3d()
    c3d["parameters"]["POINT"]["RATE"]["value"] = [float(rate_hz)]
    c3d["parameters"]["POINT"]["LABELS"]["value"] = tuple(labels)
    c3d["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    data = np.ones((4, n_markers, n_frames))
    data[:3] = np.transpose(positions_mm, (2, 1, 0))
    c3d["data"]["points"] = data
    residuals = np.zeros((1, n_markers, n_frames))
    residuals[0][np.isnan(data[0])] = -1.0
    c3d["data"]["meta_points"]["residuals"] = residuals
    c3d["data"]["meta_points"]["camera_masks"] = np.zeros((7, n_markers, n_frames), dtype=bool)
    del c3d["data"]["rotations"]
    c3d.write(str(path))
