"""Regression pin (not a physics bound) of the default study's headline numbers: the committed
report/numbers.json (or BVI_STUDY_NUMBERS) against validation/study_pin.json, whose values were recorded
from the commit and run it names, with tolerances from the run-to-run spread it states. A regenerated
report that moves them fails here until a new pin is written (`python3 -m bvi_cli.study_pin NUMBERS --write
validation/study_pin.json --commit REV --note ...`) and the move explained in that commit."""
import json
import os
from pathlib import Path

from bvi_cli.study_pin import compare

ROOT = Path(__file__).resolve().parents[1]
NUMBERS = Path(os.environ.get("BVI_STUDY_NUMBERS", ROOT / "report" / "numbers.json"))


def test_study_headline_numbers_match_their_pin():
    pin = json.loads((ROOT / "validation" / "study_pin.json").read_text())
    moved = compare(json.loads(NUMBERS.read_text())["numbers"], pin)
    assert not moved, f"against the pin of {pin['commit']}:\n" + "\n".join(moved)
