"""Hand-written minimal ``gwogm.dataset`` files for the ogm tests (no gwsim).

The A-scans are 4-cycle 128 kHz Hann tone bursts placed at the exact bistatic delays of
the first-order image sources of a rectangle's walls (closed form, computed here):
the image of the generator across a wall line, distance to the receiver ``L``, delay
``L / c``. Amplitude: 2D spreading ``sqrt(2 / L)`` (so a normal-incidence edge 1 m away,
path 2 m, peaks at 1.0 as the reference does) times a Gaussian pulse-echo directivity that
is -3 dB at ``beta`` off the axis, evaluated at the angle between the beam axis (forward
or backward) and the wall normal. The direct generator->receiver burst is included with
amplitude ``direct_amplitude``. The bursts are evaluated analytically at the sample times,
so fractional delays are exact.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import h5py
import numpy as np

C = 3200.0  # m/s, SH0 group velocity (paper 3.1)
FS = 10e6  # Hz
F0 = 128e3  # Hz
CYCLES = 4
BETA = math.radians(12.0)
RECEIVERS = ((0.025, 0.04), (-0.025, 0.04))  # m, sensor frame: R1 (larger x), R2
BURST = CYCLES / F0  # s, burst length


def burst(t: np.ndarray) -> np.ndarray:
    """4-cycle Hann-windowed sine at F0, starting at t = 0."""
    inside = (t >= 0.0) & (t <= BURST)
    w = 0.5 - 0.5 * np.cos(2.0 * np.pi * t / BURST)
    return np.where(inside, w * np.sin(2.0 * np.pi * F0 * t), 0.0)


def excitation() -> np.ndarray:
    n = int(round(BURST * FS))
    return burst(np.arange(n) / FS)


def rect_walls(rect: Sequence[float]) -> list[tuple[str, float, np.ndarray]]:
    """Walls of an axis-aligned rectangle (x0, y0, x1, y1) in the order bottom, right,
    top, left (the ids of ``truth/reflectors``): (axis, coordinate, inward normal)."""
    x0, y0, x1, y1 = rect
    return [
        ("y", y0, np.array([0.0, 1.0])),
        ("x", x1, np.array([-1.0, 0.0])),
        ("y", y1, np.array([0.0, -1.0])),
        ("x", x0, np.array([1.0, 0.0])),
    ]


def sensor_world(pose: Sequence[float], arr: float, off: Sequence[float]) -> np.ndarray:
    """World position of a sensor-frame offset for a pose and arrangement."""
    a = pose[2] + arr
    c, s = math.cos(a), math.sin(a)
    return np.array([pose[0] + c * off[0] - s * off[1], pose[1] + s * off[0] + c * off[1]])


def reflections(
    pose: Sequence[float], arr: float, rect: Sequence[float], beta: float = BETA
) -> list[dict[str, float]]:
    """First-order wall reflections of one pose/arrangement: per wall and receiver,
    delay (s), amplitude, and the perpendicular generator-wall distance (m)."""
    g = sensor_world(pose, arr, (0.0, 0.0))
    axis = np.array([math.cos(pose[2] + arr), math.sin(pose[2] + arr)])
    out = []
    for k, (ax, c0, normal) in enumerate(rect_walls(rect)):
        img = g.copy()
        i = 0 if ax == "x" else 1
        img[i] = 2 * c0 - g[i]
        # direction from generator toward the wall is -normal
        cosang = max(abs(float(np.dot(axis, -normal))), 0.0)
        psi = math.acos(min(cosang, 1.0))
        side = 1 if np.dot(axis, -normal) > 0 else -1
        d = math.exp(-0.5 * math.log(2.0) * (psi / beta) ** 2)
        for r, off in enumerate(RECEIVERS):
            rw = sensor_world(pose, arr, off)
            length = float(np.linalg.norm(rw - img))
            out.append(
                {
                    "wall": k,
                    "receiver": r,
                    "time": length / C,
                    "amplitude": math.sqrt(2.0 / length) * d,
                    "distance": abs(g[i] - c0),
                    "side": side,
                    "path_length": length,
                }
            )
    return out


def write_dataset(
    path: str | Path,
    poses: np.ndarray,
    *,
    rect: Sequence[float] = (0.0, 0.0, 1.2, 1.0),
    arrangements: Sequence[float] = (0.0, math.pi / 4, math.pi / 2),
    duration: float = 1.2e-3,
    with_truth: bool = False,
    with_reference: bool = True,
    direct_amplitude: float = 0.3,
    noise: float = 0.0,
    dead_zone: float = 0.0,
    seed: int = 0,
    scenario_toml: str | None = None,
    true_poses: np.ndarray | None = None,
) -> Path:
    """Write a minimal dataset of a rectangle plate; returns the path.

    ``true_poses`` (P, 3): where the A-scans are taken (the waves see these), stored as
    ``truth/pose`` (with ``with_truth``) while ``pose`` holds ``poses``, the believed
    ones, as a drifting robot's dataset does (docs/errors.md)."""
    path = Path(path)
    poses = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
    waves = poses if true_poses is None else np.asarray(true_poses, np.float64).reshape(-1, 3)
    t = np.arange(int(round(duration * FS))) / FS
    arrs = np.asarray(arrangements, dtype=np.float64)
    nrx = len(RECEIVERS)
    ascan = np.zeros((len(poses), len(arrs), nrx, t.size), dtype=np.float64)
    rows: dict[str, list] = {
        k: []
        for k in (
            "pose arrangement receiver mode kind order time amplitude path_length reflectors"
        ).split()
    }
    d_direct = [math.hypot(*off) for off in RECEIVERS]
    for p, pose in enumerate(waves):
        for a, arr in enumerate(arrs):
            for r in range(nrx):
                ascan[p, a, r] += direct_amplitude * burst(t - d_direct[r] / C)
            for refl in reflections(pose, arr, rect):
                if refl["amplitude"] < 1e-3:
                    continue
                ascan[p, a, refl["receiver"]] += refl["amplitude"] * burst(t - refl["time"])
                for k, v in (
                    ("pose", p),
                    ("arrangement", a),
                    ("receiver", refl["receiver"]),
                    ("mode", "SH0"),
                    ("kind", "reflection"),
                    ("order", 1),
                    ("time", refl["time"]),
                    ("amplitude", refl["amplitude"]),
                    ("path_length", refl["path_length"]),
                    ("reflectors", str(refl["wall"])),
                ):
                    rows[k].append(v)
    if noise > 0:
        ascan += np.random.default_rng(seed).normal(0.0, noise, ascan.shape)
    with h5py.File(path, "w") as f:
        f.attrs["format"] = "gwogm.dataset"
        f.attrs["format_version"] = 1
        f.attrs["software"] = "tests/ogm/synth.py"
        f.attrs["group_velocity"] = C
        f.attrs["beta"] = BETA
        f.attrs["sample_rate"] = FS
        f.attrs["frequency"] = F0
        f.attrs["dead_zone"] = dead_zone
        f.attrs["reference_distance"] = 1.0
        if scenario_toml is not None:
            f.attrs["scenario_toml"] = scenario_toml
            f.attrs["scenario_id"] = "synthetic-rect-v1"
        d = f.create_dataset("ascan", data=ascan.astype(np.float32), chunks=(1, *ascan.shape[1:]))
        d.attrs["units"] = "1"
        f["time"] = t
        f["pose"] = poses
        f["arrangement"] = arrs
        f["receiver_offset"] = np.array(RECEIVERS, dtype=np.float64)
        f["generator_offset"] = np.zeros(2)
        f["excitation"] = excitation()
        if with_reference:
            f["reference"] = burst(t - 2.0 / C).astype(np.float32)
        if with_truth:
            g = f.create_group("truth/arrivals")
            str_dt = h5py.string_dtype("utf-8")
            for k, v in rows.items():
                if k in ("mode", "kind", "reflectors"):
                    g.create_dataset(k, data=np.array(v, dtype=object), dtype=str_dt)
                elif k in ("time", "amplitude", "path_length"):
                    g[k] = np.array(v, dtype=np.float64)
                else:
                    g[k] = np.array(v, dtype=np.int32)
            x0, y0, x1, y1 = rect
            segs = np.array(
                [[x0, y0, x1, y0], [x1, y0, x1, y1], [x1, y1, x0, y1], [x0, y1, x0, y0]]
            )
            g = f.create_group("truth/reflectors")
            for i, k in enumerate(("x0", "y0", "x1", "y1")):
                g[k] = segs[:, i]
            g.create_dataset("kind", data=np.array(["outer"] * 4, dtype=object), dtype=str_dt)
            g["id"] = np.arange(4, dtype=np.int32)
            g["group"] = np.zeros(4, dtype=np.int32)
            if true_poses is not None:
                f["truth/pose"] = waves
    return path
