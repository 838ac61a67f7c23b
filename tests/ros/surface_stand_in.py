"""Test-only stand-in for the BEM surface output: for every /rotor/blade_state revolution it publishes a
/rotor/surface_pressure built by bvi_acoustics.synthetic (a paneled HART II-like blade with a prescribed
pressure, NOT a flow solution), with the revolution, control step and stamp of that revolution.
Lets the node layer run rotor -> acoustics -> controller -> rotor when the rotor solves with a
wake model that gives no surface pressure (uniform inflow).

    python surface_stand_in.py [first-only [K]] [--subscribers N]
        first-only: a surface only for the first revolution of each solution (BladeState.surface_revolution)
                    and every K-th revolution (default: never), as the BEM rotor sends them
        --subscribers N: print "surface stand-in matched N subscribers" once this writer has matched N
                    readers (discovery is per pair: a graph probe seeing the readers does not mean this
                    writer has matched them, and a sample published before the match is not delivered)
"""
import sys

import rclpy

from bvi_acoustics.synthetic import synthetic_source
from bvi_ros.wire import fill, message_class, topic_qos
from bvi_ros.runtime import ros_init, shutdown, spin_until, stop_event


def main():
    ros_init()
    stop = stop_event()
    node = rclpy.create_node("surface_stand_in")
    pub = node.create_publisher(message_class("bvi_msgs/msg/SurfacePressure"), "/rotor/surface_pressure",
                                topic_qos("/rotor/surface_pressure"))
    cache = {}
    args = sys.argv[1:]
    wanted = 0
    if "--subscribers" in args:
        i = args.index("--subscribers")
        wanted = int(args[i + 1])
        del args[i:i + 2]
    first_only = args[:1] == ["first-only"]
    every = int(args[1]) if len(args) > 1 else 0

    def on_state(msg):
        repeat = every and msg.revolution % every == 0
        if first_only and msg.revolution != msg.surface_revolution and not repeat:
            return
        n = msg.n_azimuth
        if n not in cache:
            cache[n] = synthetic_source(n_azimuth=n, n_chordwise=16, n_spanwise=8)
        out = fill(message_class("bvi_msgs/msg/SurfacePressure")(), cache[n], revolution=msg.revolution,
                   control_step=msg.control_step, n_azimuth=n)
        out.header = msg.header
        pub.publish(out)
    node.create_subscription(message_class("bvi_msgs/msg/BladeState"), "/rotor/blade_state", on_state,
                             topic_qos("/rotor/blade_state"))
    print("surface stand-in ready", flush=True)
    if wanted:
        def on_matched():
            if pub.get_subscription_count() >= wanted:
                print(f"surface stand-in matched {wanted} subscribers", flush=True)
                timer.cancel()
        timer = node.create_timer(0.05, on_matched)
    spin_until(node, stop)
    shutdown(node)


if __name__ == "__main__":
    sys.exit(main())
