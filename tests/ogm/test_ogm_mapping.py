"""Maps of hand-written datasets (no gwsim), the map file, PNG, ROS map and the CLI."""

from __future__ import annotations

import math

import h5py
import numpy as np
import pytest
import synth

import ogm
from gwogm.cli import main
from ogm.echoes import EchoTable
from ogm.grid import GridSpec

EXTENT = (-0.05, -0.05, 1.25, 1.15)


@pytest.fixture(scope="module")
def edge_map(tmp_path_factory):
    """Poses along y = 0.6 under the top edge y = 1.0 of a 1.2 x 1.0 m rectangle, EMATs
    at 90 deg, 1 cm steps: the top edge 0.4 m ahead, the bottom edge 0.6 m behind. No
    truth group, no reference (normalised to the direct signal)."""
    xs = np.arange(0.2, 1.0001, 0.01)
    poses = np.column_stack([xs, np.full(xs.size, 0.6), np.zeros(xs.size)])
    path = synth.write_dataset(
        tmp_path_factory.mktemp("edge") / "edge.h5", poses, arrangements=(math.pi / 2,),
        with_reference=False,
    )  # fmt: skip
    ds = ogm.read_dataset(path)
    assert ds.truth is None
    return ds, ogm.build_map(ds, ogm.MappingParams(extent=EXTENT))


def _p(m, x, y):
    r, c = m.grid.world_to_index(x, y)
    return float(m.probability[r, c])


def test_straight_edge_occupied_interior_free_beyond_unknown(edge_map):
    _, m = edge_map
    for x in np.arange(0.3, 0.901, 0.01):
        assert _p(m, x, 0.9995) >= 0.65, x  # the edge cells
        # between sensor and edge; from 0.1 m on, where a cone (12 deg) is >= 4 steps wide
        for y in np.arange(0.7, 0.99, 0.02):
            assert _p(m, x, y) <= 0.25, (x, y)
        for y in (1.005, 1.02, 1.1):
            assert _p(m, x, y) == 0.5, (x, y)  # beyond the edge
        assert _p(m, x, 0.0005) >= 0.65, x  # the bottom edge, seen backward


def test_map_file_round_trip(edge_map, tmp_path):
    ds, m = edge_map
    out = tmp_path / "map.h5"
    ogm.write_map(m, out)
    back = ogm.read_map(out)
    assert np.array_equal(back.log_odds, m.log_odds)
    assert back.grid == m.grid
    assert back.source_sha256 == ogm.sha256_of(ds.path)
    assert back.params["z_max"] == 3.0 and back.params["extent"] == EXTENT
    for k, v in m.echoes.columns().items():
        np.testing.assert_array_equal(getattr(back.echoes, k), v)
    with h5py.File(out) as f:
        assert f.attrs["format"] == "gwogm.map" and f.attrs["format_version"] == 1
        assert list(f["log_odds"].attrs["origin"]) == [-0.05, -0.05]
        assert {"pose", "arrangement", "direction", "range", "amplitude"} <= set(f["echoes"])
    assert [p.name for p in tmp_path.iterdir()] == ["map.h5"]  # no temporary left


def test_png_written(edge_map, tmp_path):
    _, m = edge_map
    ogm.write_png(m, tmp_path / "m.png")
    assert (tmp_path / "m.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def _tiny_map():
    """3 rows x 4 cols: row 0 (bottom) occupied, row 1 free, row 2 unknown."""
    lo = np.array([[3.0] * 4, [-2.0] * 4, [0.0] * 4], dtype=np.float32)
    empty = EchoTable.from_columns({c: [] for c in ogm.echoes.ECHO_COLUMNS})
    return ogm.OccupancyMap(lo, GridSpec((0.5, -1.25), 0.25, (3, 4)), empty, {}, "x", "0")


def test_ros_map_reads_back(tmp_path):
    pgm, yaml = ogm.write_ros_map(_tiny_map(), tmp_path / "m")
    fields = dict(line.split(": ", 1) for line in open(yaml).read().splitlines())
    assert fields == {
        "image": "m.pgm",
        "mode": "trinary",
        "resolution": "0.25",
        "origin": "[0.5, -1.25, 0.0]",
        "negate": "0",
        "occupied_thresh": "0.65",
        "free_thresh": "0.25",
    }
    data = open(pgm, "rb").read()
    header = [t for t in data.split(b"\n", 4)[:4] if not t.startswith(b"#")]
    assert header == [b"P5", b"4 3", b"255"]
    pix = np.frombuffer(data[-12:], dtype=np.uint8).reshape(3, 4)
    # first PGM row is the top of the map (grid row 2, unknown)
    assert pix[:, 0].tolist() == [205, 254, 0]


def test_cli_map(edge_map, tmp_path, capsys):
    ds, _ = edge_map
    out = tmp_path / "m.h5"
    code = main(
        [
            "map", ds.path, "-o", str(out), "--png", str(tmp_path / "m.png"),
            "--ros-map", str(tmp_path / "ros"), "--resolution", "0.004",
            "--threshold-db", "-20", "--echoes-per-direction", "1", "--beta-deg", "12",
        ]
    )  # fmt: skip
    assert code == 0
    m = ogm.read_map(out)
    assert m.grid.resolution == 0.004 and m.params["echoes_per_direction"] == 1
    assert (tmp_path / "ros.pgm").exists() and (tmp_path / "ros.yaml").exists()


@pytest.mark.parametrize("kind", ["text", "foreign", "missing-var", "absent"])
def test_cli_bad_input_exit_2(tmp_path, capsys, kind):
    src = tmp_path / "bad.h5"
    if kind == "text":
        src.write_text("not a dataset")
    elif kind == "foreign":
        with h5py.File(src, "w") as f:
            f["x"] = np.zeros(3)
    elif kind == "missing-var":
        synth.write_dataset(src, np.array([[0.4, 0.5, 0.0]]))
        with h5py.File(src, "a") as f:
            del f["time"]
    out = tmp_path / "m.h5"
    assert main(["map", str(src), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("gwogm: error: ")
    assert not out.exists()


def test_cli_bad_parameter_exit_2(edge_map, tmp_path, capsys):
    ds, _ = edge_map
    out = tmp_path / "m.h5"
    assert main(["map", ds.path, "-o", str(out), "--beta-deg", "120"]) == 2
    assert "beta" in capsys.readouterr().err
    assert not out.exists()


def test_map_file_writes_all_outputs(edge_map, tmp_path):
    ds, _ = edge_map
    params = ogm.MappingParams(resolution=0.005, extent=EXTENT)
    m = ogm.map_file(
        ds.path, tmp_path / "m.h5", params=params, png=tmp_path / "m.png",
        ros_prefix=tmp_path / "r",
    )  # fmt: skip
    assert m.grid.resolution == 0.005
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.h5", "m.png", "r.pgm", "r.yaml"]
    assert ogm.read_map(tmp_path / "m.h5").source_dataset == ds.path


def test_read_map_rejects_a_dataset(edge_map):
    ds, _ = edge_map
    with pytest.raises(ogm.DatasetFormatError, match="not a gwogm map"):
        ogm.read_map(ds.path)
