"""``gwogm simulate``, ``gwogm plot ascan|bscan`` and ``gwogm sweep`` from the command line."""

from __future__ import annotations

import sys
from pathlib import Path

import h5py
import pytest

from gwogm.cli import main

sys.path.insert(0, str(Path(__file__).parents[1] / "gwsim"))
from simcases import RECT_TOML  # noqa: E402

SCENARIO = RECT_TOML.format(
    att=0.5,
    receivers="[[0.025, 0.04], [-0.025, 0.04]]",
    duration=0.8e-3,
    order=1,
    snr=40.0,
    step=0.1,
    path="[[0.5, 0.5], [0.8, 0.5]]",
)


@pytest.fixture(scope="module")
def dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = tmp_path_factory.mktemp("cli")
    scen = d / "rect.toml"
    scen.write_text(SCENARIO)
    out = d / "d.h5"
    assert (
        main(
            [
                "simulate",
                str(scen),
                "-o",
                str(out),
                "--workers",
                "1",
                "--quiet",
                "--seed",
                "4",
                "--set",
                "noise.snr_db=35",
            ]
        )
        == 0
    )
    return out


def test_simulate_writes_what_was_asked(dataset: Path) -> None:
    with h5py.File(dataset) as f:
        assert f["ascan"].shape[:3] == (4, 1, 2)
        assert f.attrs["seed"] == 4
        assert "snr_db = 35.0" in f.attrs["scenario_toml"]


def test_plot_ascan_and_bscan(dataset: Path, tmp_path: Path) -> None:
    a, b = tmp_path / "a.png", tmp_path / "b.png"
    assert main(["plot", "ascan", str(dataset), "--pose", "2", "-o", str(a)]) == 0
    assert main(["plot", "bscan", str(dataset), "-o", str(b)]) == 0
    for p in (a, b):
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_bad_inputs_exit_2(
    dataset: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "x.png"
    assert main(["plot", "ascan", str(dataset), "--pose", "99", "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "--pose 99" in err and len(err.splitlines()) == 1
    assert main(["plot", "ascan", str(tmp_path / "missing.h5"), "-o", str(out)]) == 2
    assert main(["simulate", "no-such-scenario-v1", "-o", str(tmp_path / "d.h5")]) == 2
    assert main(["sweep", "paper-weld-sweep-v1", "--frequencies", "3:1:1", "-o", str(out)]) == 2
    assert not out.exists() and not (tmp_path / "d.h5").exists()


def test_sweep_picture(tmp_path: Path) -> None:
    out = tmp_path / "sweep.png"
    assert (
        main(
            [
                "sweep",
                "paper-weld-sweep-v1",
                "--frequencies",
                "120e3,200e3",
                "--quiet",
                "-o",
                str(out),
            ]
        )
        == 0
    )
    assert out.read_bytes()[:4] == b"\x89PNG"
    assert out.stat().st_size > 10_000


def test_map_no_shadowing_flag(dataset: Path, tmp_path: Path) -> None:
    """``gwogm map --no-shadowing`` maps with the free rule without shadowing (docs/mapping.md,
    section 2) and says so."""
    import ogm

    a, b = tmp_path / "a.h5", tmp_path / "b.h5"
    assert main(["map", str(dataset), "-o", str(a)]) == 0
    assert main(["map", str(dataset), "-o", str(b), "--no-shadowing"]) == 0
    ma, mb = ogm.read_map(a), ogm.read_map(b)
    assert bool(ma.params["shadowing"]) is True and bool(mb.params["shadowing"]) is False
    assert ma.log_odds.shape == mb.log_odds.shape
