"""Which other nodes publish on the command topic (a second controller, any node): the controller node's
periodic graph check, without rclpy (it is given rclpy's TopicEndpointInfo list).

A writer whose node the graph does not name yet (`UNNAMED`: its participant's node list not yet received,
on a loaded machine for up to a second, the guard's writer too) counts only once it has stayed unnamed for
UNNAMED_GRACE_S: a writer of no ROS node, which the graph never names, is still caught.
"""
from __future__ import annotations

UNNAMED = '_NODE_NAME_UNKNOWN_'    # rmw's node name of an endpoint whose node it does not know (yet)
UNNAMED_GRACE_S = 3.0              # how long a writer may stay unnamed before it counts as another commander


def other_commanders(publishers, own_name: str, ignored_node: str, unnamed_counts: bool) -> list[str]:
    """The nodes ('/ns/name', sorted) of the command topic's publishers that are another commander: not this
    node (own_name, once: a namesake elsewhere still counts), not ignored_node (the guard, whose zero on
    silence is by design), an unnamed one only if unnamed_counts."""
    names = sorted(f'{p.node_namespace.rstrip("/")}/{p.node_name}' for p in publishers
                   if p.node_name != ignored_node and (p.node_name != UNNAMED or unnamed_counts))
    if own_name in names:
        names.remove(own_name)
    return names


class CommanderWatch:
    """other_commanders over successive checks, with the grace of an unnamed writer timed across them."""

    def __init__(self, own_name: str, ignored_node: str):
        self.own_name, self.ignored_node = own_name, ignored_node
        self.unnamed_since_s: float | None = None     # since when an unnamed writer is on the topic

    def others(self, publishers, now_s: float) -> str:
        """The other commanders of this check, ', '-joined ('' if none); now_s: a monotonic clock."""
        if not any(p.node_name == UNNAMED for p in publishers):
            self.unnamed_since_s = None
        elif self.unnamed_since_s is None:
            self.unnamed_since_s = now_s
        unnamed_counts = self.unnamed_since_s is not None and now_s - self.unnamed_since_s >= UNNAMED_GRACE_S
        return ', '.join(other_commanders(publishers, self.own_name, self.ignored_node, unnamed_counts))
