"""bvi_ros.runtime.stop_event / interruptible: SIGTERM sets the stop event; inside an interruptible
computation it also interrupts the computation there; outside, the computation goes on."""
import os
import signal
import time

import pytest


@pytest.fixture
def restored_handlers():
    old = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    yield
    for s, h in old.items():
        signal.signal(s, h)


def test_sigterm_interrupts_only_an_interruptible_computation(restored_handlers):
    from bvi_ros.runtime import StopSignal, interruptible, stop_event
    stop = stop_event()
    assert isinstance(stop, StopSignal) and signal.getsignal(signal.SIGTERM) is stop
    os.kill(os.getpid(), signal.SIGTERM)  # outside: only the event
    time.sleep(0.01)
    assert stop.is_set() and not stop.busy.is_set()
    stop.clear()
    t0 = time.monotonic()
    with pytest.raises(KeyboardInterrupt, match=f"signal {int(signal.SIGTERM)}"):
        with interruptible():
            assert stop.busy.is_set()
            os.kill(os.getpid(), signal.SIGTERM)
            while time.monotonic() - t0 < 5.0:
                sum(range(1000))
    assert time.monotonic() - t0 < 5.0 and stop.is_set() and not stop.busy.is_set()  # before the loop's end


def test_interruptible_without_the_handler_changes_nothing(restored_handlers):
    from bvi_ros.runtime import interruptible
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    with interruptible():  # no StopSignal installed: no state to set, nothing raised
        pass
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL
