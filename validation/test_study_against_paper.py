"""The study's rotor-level numbers against the paper's (Sec. 4.2 / 4.3, Figs. 6-12, Tables 2-3), from the
study's numbers.json (`report/numbers.json`, or the file named by BVI_STUDY_NUMBERS). Not in CI: the study
at the paper's resolution takes more than an hour on the 2-core machine (`python3 bvi.py study`).

How far we accept to be: the same sign and within a factor of 2 (bvi_cli.study_report._flag, the flags of
the report's headline table). A factor 2 because the paper does not publish its weights W_z, W_u, its
microphone position or its mass distribution ([weights], [mic], [structure] in the report), each of which
scales the control effort and the reductions; closer than that is not a claim this reproduction makes.

    python3 bvi.py test validation/test_study_against_paper.py
"""
import json
import os
from pathlib import Path

import numpy as np
import pytest

from bvi_cli.study_report import FIGS, PAPER, _flag

ROOT = Path(__file__).resolve().parents[1]
NUMBERS = Path(os.environ.get("BVI_STUDY_NUMBERS", ROOT / "report" / "numbers.json"))
STAGES = ("control_torsion_only", "control_full")  # the paper's two closed loops (Sec. 4.2, 4.3)


@pytest.fixture(scope="module")
def numbers():
    if not NUMBERS.is_file():
        pytest.fail(f"{NUMBERS} missing: run `python3 bvi.py study` first")
    return json.loads(NUMBERS.read_text())["numbers"]


def _within(paper, ours, what):
    flag = _flag(paper, ours)
    assert flag == "ok", f"{what}: ours {ours:+.4g}, paper {paper:+.4g} ({flag.strip('*')})"


@pytest.mark.parametrize("stage", STAGES)
def test_tip_twist_peak_to_peak(numbers, stage):
    """Tip torsion difference controlled - uncontrolled, peak-to-peak: paper 0.6 deg (Fig. 6), 0.45 (Fig. 10)."""
    _within(PAPER[stage]["p2p_deg"], numbers[stage]["tip_torsion_difference_p2p_deg"], f"{stage} tip twist p2p (deg)")


@pytest.mark.parametrize("stage", STAGES)
def test_control_variables_norm(numbers, stage):
    """2-norm of the eight converged control variables against Table 2 (0.28 deg) / Table 3 (0.14 deg)."""
    paper = float(np.linalg.norm(PAPER["table2_deg" if FIGS[stage].table == "Table 2" else "table3_deg"]))
    ours = float(np.linalg.norm(list(numbers[stage]["u_deg"].values())))
    _within(paper, ours, f"{stage} |u| (deg)")


@pytest.mark.parametrize("stage", STAGES)
def test_plane_bvispl_largest_reduction(numbers, stage):
    """Largest BVISPL reduction on the plane 2.3 m below the hub: paper -7 dB (Fig. 8), -2.7 dB (Fig. 12)."""
    _within(PAPER[stage]["bvispl_min_db"], numbers[stage]["map_stats"]["bvispl_db"]["min_db"],
            f"{stage} plane BVISPL max reduction (dB)")


@pytest.mark.parametrize("stage", STAGES)
def test_plane_bvispl_largest_increase(numbers, stage):
    """Largest BVISPL increase on the plane: paper +2.5 dB (Fig. 8), +3 dB (Fig. 12)."""
    _within(PAPER[stage]["bvispl_max_db"], numbers[stage]["map_stats"]["bvispl_db"]["max_db"],
            f"{stage} plane BVISPL max increase (dB)")


def test_dominant_window_harmonics(numbers):
    """The baseline's dominant harmonics of the windowed >= 7/rev Cn M^2 at 0.87 R: paper 4 and 5 (Fig. 4b)."""
    ours = sorted(numbers["baseline_full"]["uncontrolled"]["dominant_window_harmonics"])
    assert ours == sorted(PAPER["dominant_window_harmonics"]), ours
