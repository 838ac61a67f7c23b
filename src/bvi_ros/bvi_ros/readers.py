"""Who reads a writer's topic: the start-up wait of a node whose first messages must reach named readers.

DDS matches each writer-reader pair on its own, so a count of matched readers can be made up by readers of
other processes (a second launch's controller and monitor, the study's watcher) before the one that must not
miss the first message (the recorder) is matched: the wait is by count and by name, and a reader on the graph
counts only once the writer's matched count covers every reader the graph shows (discovery comes before matching).
"""


def reader_names(text: str) -> set:
    """The node names of a comma-separated parameter ('bvi_recorder, bvi_acoustics'), blanks dropped."""
    return {n.strip() for n in str(text).split(",") if n.strip()}


def readers_missing(node, publisher, topic: str, count: int, names=()) -> str:
    """'' once count readers are matched to publisher, every node in names subscribes to topic (a fully
    qualified name, '/rotor/blade_state') and, with names, every reader the graph shows is matched (a reader on
    the graph is not yet matched to this writer); else what is missing, for a log line."""
    matched = publisher.get_subscription_count()
    absent, known = set(names), None
    if absent:
        infos = node.get_subscriptions_info_by_topic(topic)
        absent -= {i.node_name for i in infos}
        known = len(infos)
    parts = ([f"{matched} of {count} readers matched"] if matched < count else []) + \
        ([f"not yet subscribed: {', '.join(sorted(absent))}"] if absent else []) + \
        ([f"{matched} of the {known} readers on the graph matched"] if known is not None and matched < known else [])
    return f"{topic}: " + "; ".join(parts) if parts else ""
