"""The full pipeline on the paper scenarios: CI regression gate and paper reproduction.

Targets at the top (paper section 4.2, Fig. 14b; issue 5 item 9). They are not loosened
when the pipeline misses them: such tests are marked xfail with the measured numbers, so
the shortfall stays visible in every test run until the physics or mapping is fixed.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from eval.make_baselines import BASELINE_IDS, baseline_path
from eval.testing import assert_no_regression

PAPER_SIGMA_MM = 1.7  # paper 4.2: range accuracy < 1.7 mm (1 sigma)
MAX_ABS_BIAS_MM = 1.0  # issue 5 item 9
MIN_FEATURE_RECALL = 0.8  # issue 5 item 9: the hole and the angled cut are found

pytestmark = pytest.mark.slow


def test_baselines_exist_for_the_gated_scenarios():
    for sid in BASELINE_IDS:
        doc = json.loads(baseline_path(sid).read_text())
        assert doc["format"] == "gwogm.baseline" and doc["source"]["scenario_id"] == sid


def test_lab_plate_no_regression(lab_run):
    assert_no_regression(lab_run.scores, baseline_path("paper-lab-plate-v1"))


def test_fea_plate_no_regression(fea_run):
    assert_no_regression(fea_run.scores, baseline_path("paper-fea-plate-v1"))


def test_matched_reflectors_are_first_order_paths_of_the_simulator(lab_run):
    """Outside truth: every echo the evaluator matches to a segment must correspond to a
    first-order reflection off that segment in the simulator's own ``truth/arrivals``
    for the same pose and arrangement."""
    import ogm

    ds = ogm.read_dataset(lab_run.files["data"])
    arr = ds.truth.arrivals
    first = (arr["kind"] == "reflection") & (arr["order"] == 1)
    seen = set(
        zip(arr["pose"][first], arr["arrangement"][first], arr["reflectors"][first], strict=True)
    )
    ids = np.asarray(ds.truth.reflectors["id"])
    m = lab_run.scored.range.match
    e = lab_run.scored.omap.echoes
    matched = np.nonzero(m.matched)[0]
    assert len(matched) > 100
    missing = [
        i for i in matched
        if (int(e.pose[i]), int(e.arrangement[i]), str(ids[m.segment[i]])) not in seen
    ]  # fmt: skip
    assert not missing, f"{len(missing)} matched echoes have no simulated first-order path"


def test_paper_lab_range_accuracy(lab_run):
    """Paper 4.2 / Fig. 14b: range sigma <= 1.7 mm, |bias| < 1 mm at 30 dB. Measured on
    seed 0: sigma 1.45 mm, bias -0.36 mm (2.39 mm before the two-echo fit of
    ogm.matched separated the edge + side-wall multipath from the edge echo)."""
    r = lab_run.scores["range"]
    assert lab_run.scores["inputs"]["overrides"] == {}
    assert r["n"] >= 50
    assert r["sigma_mm"] <= PAPER_SIGMA_MM
    assert abs(r["bias_mm"]) < MAX_ABS_BIAS_MM


@pytest.mark.xfail(
    reason="measured on paper-fea-plate-v1 seed 0 (wall model): hole recall 0.68, cut 1.00 "
    "(cone model: hole 0.69, sides bottom 1.00, left 1.00, right 0.72, top 0.04): the "
    "hole's top side is seen only from the 25 cm corridor, 8 cm behind the sensor, where "
    "its echo (50 us) and the top edge's (17 cm ahead, 106 us) overlap within the "
    "6-period EMAT's ~125 us echo and the direct signal's tail; a second corridor pass "
    "at y = 0.93 m gave 0.75 with the cone model (not adopted: F1 fell to 0.64)",
    strict=True,
)
def test_paper_fea_hole_and_cut_found(fea_run):
    pf = fea_run.scores["map"]["per_feature"]
    assert pf["hole"] >= MIN_FEATURE_RECALL
    assert pf["cut"] >= MIN_FEATURE_RECALL


#: Issue 16 targets of the wall model (median over seeds 0-4; gated here on seed 0).
WALL_TARGETS = {"fea": (0.85, 0.80), "lab": (0.88, 0.85)}


def test_wall_model_maps_the_paper_plates(fea_run, lab_run):
    """Issue 16: the default wall model's F1 and precision on the paper's plates, seed 0
    (measured 0.968 / 0.988 FEA, 0.970 / 0.980 lab; medians of seeds 0-4 0.960 / 0.970
    and 0.972 / 0.983)."""
    for name, run in (("fea", fea_run), ("lab", lab_run)):
        f1, prec = WALL_TARGETS[name]
        m = run.scores["map"]
        assert m["f1"] >= f1, (name, m["f1"])
        assert m["precision"] >= prec, (name, m["precision"])


@pytest.mark.xfail(
    reason="measured on paper-lab-plate-v2 seed 0 with the multimode weld model: range sigma "
    "2.24 mm, 1.3 % over 1.3 x 1.7 mm; clear paths 1.09 mm (n 202), the edge echoes through "
    "the 2 mm cap / 1 mm root weld 3.98 mm (n 63; 3.32 mm with the single-mode model, "
    "which gave 2.08 mm in all): the weld now reflects and delays SH0 more (its trapped-SH1 "
    "resonance, docs/physics.md section 5), distorting the echoes that cross it twice",
    strict=True,
)
def test_calibrated_lab_scenario_range_sigma_near_the_paper(lab_v2_run):
    """Issue 8: paper-lab-plate-v2 (v1 plus the laboratory error sources, sizes from their
    reasons in its description) gives a range sigma within 30 % of the paper's 1.7 mm
    (Fig. 14b). Measured on seed 0: 2.24 mm (xfail reason); v1 without the sources gives
    1.43 mm (docs/errors.md)."""
    r = lab_v2_run.scores["range"]
    assert r["n"] >= 50
    assert 0.7 * PAPER_SIGMA_MM <= r["sigma_mm"] <= 1.3 * PAPER_SIGMA_MM
    assert "pose" in lab_v2_run.scores  # truth/pose present: drift is reported
