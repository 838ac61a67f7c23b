"""bvi_ros.readers: the start-up wait by count and by name (fakes of an rclpy node and publisher)."""
from types import SimpleNamespace

from bvi_ros.readers import reader_names, readers_missing


def _fakes(matched, subscribers):
    node = SimpleNamespace(get_subscriptions_info_by_topic=lambda topic: [SimpleNamespace(node_name=n)
                                                                           for n in subscribers.get(topic, [])])
    return node, SimpleNamespace(get_subscription_count=lambda: matched)


def test_reader_names():
    assert reader_names(" bvi_recorder, ,bvi_acoustics ") == {"bvi_recorder", "bvi_acoustics"}
    assert reader_names("") == set()


def test_ready_only_with_the_count_and_every_name():
    topic = "/rotor/blade_state"
    node, pub = _fakes(2, {topic: ["bvi_launch_monitor", "bvi_atr_controller"]})
    assert readers_missing(node, pub, topic, 2) == ""
    assert readers_missing(node, pub, topic, 3) == f"{topic}: 2 of 3 readers matched"
    assert readers_missing(node, pub, topic, 2, {"bvi_recorder", "bvi_acoustics"}) == \
        f"{topic}: not yet subscribed: bvi_acoustics, bvi_recorder"
    node, pub = _fakes(3, {topic: ["bvi_launch_monitor", "bvi_recorder", "bvi_acoustics"]})
    assert readers_missing(node, pub, topic, 3, {"bvi_recorder", "bvi_acoustics"}) == ""
    # named readers on the graph but one of them not yet matched to this writer
    node, pub = _fakes(2, {topic: ["bvi_launch_monitor", "bvi_recorder", "bvi_acoustics"]})
    assert readers_missing(node, pub, topic, 2, {"bvi_recorder", "bvi_acoustics"}) == \
        f"{topic}: 2 of the 3 readers on the graph matched"
    assert readers_missing(node, pub, topic, 2) == ""  # without names the count alone
    # a name subscribed to another topic only does not count
    node, pub = _fakes(3, {"/rotor/surface_pressure": ["bvi_recorder"]})
    assert "bvi_recorder" in readers_missing(node, pub, topic, 0, {"bvi_recorder"})
