"""Make the source packages importable when pytest runs from the repository root."""
import sys
from pathlib import Path

_ROOT = Path(__file__).resolve().parent
for _pkg in ("bvi_rotor_sim", "bvi_acoustics", "bvi_atr_controller"):
    _path = str(_ROOT / "src" / _pkg)
    if _path not in sys.path:
        sys.path.insert(0, _path)
