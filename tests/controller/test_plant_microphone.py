"""The identification plant hears the microphone the controller listens to in the loop: the acoustics
node's controller microphone (bvi_acoustics.observers.CONTROLLER_MIC, found by name in the observers
file), not another one of the file; and the database key changes with the microphone, so a database built
for one microphone is never reused for another."""
import numpy as np

from bvi_acoustics.observers import CONTROLLER_MIC, load_microphones
from bvi_atr_controller.plant import RotorPlant
from bvi_rotor_sim.case import load_case
from tests.conftest import ROOT

COARSE = ROOT / "src/bvi_rotor_sim/config/hart2_coarse.yaml"


def _never(*a, **k):
    raise AssertionError("no solve expected")


def test_plant_default_microphone_is_the_controller_microphone():
    mics = load_microphones()
    assert len(mics.names) >= 2  # another microphone exists that the plant could pick by mistake
    controller = mics.position_m[mics.names.index(CONTROLLER_MIC)]
    plant = RotorPlant(load_case(COARSE), solve=_never)
    np.testing.assert_array_equal(plant.mic_position_m, controller)
    others = [p for n, p in zip(mics.names, mics.position_m) if n != CONTROLLER_MIC]
    assert all(np.linalg.norm(np.asarray(p) - plant.mic_position_m) > 0.1 for p in others)


def test_database_key_changes_with_the_microphone():
    case = load_case(COARSE)
    mics = load_microphones()
    k0 = RotorPlant(case, solve=_never).key
    k1 = RotorPlant(case, solve=_never, mic_position_m=mics.position_m[1]).key
    assert k0 != k1
