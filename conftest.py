"""Make the source packages importable when pytest runs outside the bootstrapped environment.

Inside it (`python3 bvi.py test`, BVI_IN_ENV=1) they come from the colcon install, as in the node
processes: one import path per module, so numba's on-disk cache is shared by the tests and the nodes."""
import os
import sys
from pathlib import Path

_ROOT = Path(__file__).resolve().parent
if os.environ.get("BVI_IN_ENV") != "1":
    for _pkg in ("bvi_rotor_sim", "bvi_acoustics", "bvi_atr_controller", "bvi_ros"):
        _path = str(_ROOT / "src" / _pkg)
        if _path not in sys.path:
            sys.path.insert(0, _path)
