"""The ROS runtime every node of the project shares: the wire contract's topics and QoS, message
filling and reading (`wire`), and a node's start-up, parameters and shutdown (`runtime`).

The numerical cores never import this package; nodes and the system layer (bvi_cli) do."""
