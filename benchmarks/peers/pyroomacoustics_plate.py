"""The pyroomacoustics peer of ``gwogm simulate paper-fea-plate-v1 --workers 1``.

    python -m benchmarks.peers.pyroomacoustics_plate SENSORS.npz OUT.h5

What a user of pyroomacoustics would write to simulate the same acquisition: the plate's
outline and hole as 2D walls (plate on the left of every wall, the segments of
``gwsim.paths.PathGeometry``), c = 3200 m/s, fs = 10 MHz, image sources to order 3, one
room per sensor position (source = generator, two microphones = receivers), 1080 room
impulse responses (180 poses x 3 arrangements x 2 receivers), each cut or padded to the
2 ms record and written as float32 to an HDF5 file with the dataset file's filters
(shuffle, gzip level 1). ``SENSORS.npz`` holds the world positions (``generator``
(n, 2), ``receivers`` (n, 2, 2), m), ``outline`` and ``hole`` (m), ``order``,
``duration`` (s); the benchmark writes it from the scenario beforehand, untimed, so that
this script imports nothing of gwogm.
"""

from __future__ import annotations

import sys

import h5py
import numpy as np
import pyroomacoustics as pra

C = 3200.0  # m/s, the plate's shear velocity (paper-fea-plate-v1)
FS = 10_000_000  # Hz


def _walls(outline: np.ndarray, hole: np.ndarray) -> list[object]:
    """Outer ring counter-clockwise, hole ring clockwise: the plate left of every wall."""
    rings = [outline, hole[::-1]]
    walls: list[object] = []
    for ring in rings:
        for a, b in zip(ring, np.roll(ring, -1, axis=0), strict=True):
            walls.append(pra.wall_factory(np.array([a, b]).T, [0.0], [0.0], f"w{len(walls)}"))
    return walls


def main(argv: list[str]) -> int:
    sensors, out = argv
    z = np.load(sensors)
    gen, rxs = z["generator"], z["receivers"]
    order, n_time = int(z["order"]), int(round(float(z["duration"]) * FS))
    walls = _walls(z["outline"], z["hole"])
    signals = np.zeros((len(gen), rxs.shape[1], n_time), dtype=np.float32)
    for i in range(len(gen)):
        room = pra.Room(walls, fs=FS, max_order=order)
        room.set_sound_speed(C)
        room.add_source(gen[i])
        room.add_microphone_array(rxs[i].T)
        room.compute_rir()
        for m in range(rxs.shape[1]):
            rir = room.rir[m][0][:n_time]
            signals[i, m, : len(rir)] = rir
    with h5py.File(out, "w") as f:
        f.create_dataset(
            "rir", data=signals, chunks=(1, rxs.shape[1], n_time),
            compression="gzip", compression_opts=1, shuffle=True,
        )  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
