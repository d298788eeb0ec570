"""QoS profiles in rosbag2's version-9 YAML form (metadata.yaml and MCAP channel metadata).

A profile is a mapping: history, depth, reliability, durability, deadline, lifespan, liveliness,
liveliness_lease_duration, avoid_ros_namespace_conventions. Version 9 writes the policies as rmw
strings ('keep_last', 'reliable', ...); version 8 and older wrote their enum integers, which we
also accept when reading. Durations are {sec, nsec}; infinite is the rmw value 9223372036 s 854775807 ns.
"""
from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

import yaml
from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile, ReliabilityPolicy

_POLICIES = (('history', HistoryPolicy), ('reliability', ReliabilityPolicy),
             ('durability', DurabilityPolicy), ('liveliness', LivelinessPolicy))
_DURATIONS = ('deadline', 'lifespan', 'liveliness_lease_duration')
RECORDED_DEFAULT_QOS = QoSProfile(depth=10)
"""The profile recorded for a topic whose offer is not known (rclpy's defaults, keep last 10)."""


def _duration_dict(duration: Duration) -> dict[str, int]:
    nanoseconds = duration.nanoseconds
    return {'sec': nanoseconds // 1_000_000_000, 'nsec': nanoseconds % 1_000_000_000}


def qos_to_dict(profile: QoSProfile) -> dict[str, Any]:
    """One profile in rosbag2 version-9 form (keys in rosbag2's order)."""
    return {
        'history': profile.history.name.lower(),
        'depth': int(profile.depth),
        'reliability': profile.reliability.name.lower(),
        'durability': profile.durability.name.lower(),
        'deadline': _duration_dict(profile.deadline),
        'lifespan': _duration_dict(profile.lifespan),
        'liveliness': profile.liveliness.name.lower(),
        'liveliness_lease_duration': _duration_dict(profile.liveliness_lease_duration),
        'avoid_ros_namespace_conventions': bool(profile.avoid_ros_namespace_conventions),
    }


def _policy(enum, value: Any):
    if isinstance(value, int):
        return enum(value)
    try:
        return enum[str(value).upper()]
    except KeyError:
        raise ValueError(f'unknown {enum.__name__} {value!r}') from None


def qos_from_dict(entry: Mapping[str, Any]) -> QoSProfile:
    """A QoSProfile from a version-9 (strings) or older (integers) rosbag2 mapping."""
    kwargs: dict[str, Any] = {name: _policy(enum, entry[name]) for name, enum in _POLICIES}
    kwargs['depth'] = int(entry.get('depth', 10)) or 10
    for name in _DURATIONS:
        value = entry.get(name, {'sec': 0, 'nsec': 0})
        kwargs[name] = Duration(nanoseconds=int(value['sec']) * 1_000_000_000 + int(value['nsec']))
    kwargs['avoid_ros_namespace_conventions'] = bool(entry.get('avoid_ros_namespace_conventions', False))
    return QoSProfile(**kwargs)


class _PlainDumper(yaml.SafeDumper):
    """Block-style YAML without anchors/aliases (a repeated mapping is written out again)."""

    def ignore_aliases(self, data: Any) -> bool:
        return True


def dump_yaml(document: Any, stream=None):
    """YAML as rosbag2 (yaml-cpp) writes it: block style, keys in the given order, no aliases."""
    return yaml.dump(document, stream, Dumper=_PlainDumper, sort_keys=False, default_flow_style=False)


def profiles_to_yaml(profiles: Iterable[Mapping[str, Any]]) -> str:
    """The `offered_qos_profiles` string of an MCAP channel (a YAML list, as rosbag2 writes it)."""
    return dump_yaml([dict(p) for p in profiles])


def profiles_from_yaml(text: str) -> list[dict[str, Any]]:
    """Parse a channel's `offered_qos_profiles` string ('' means none)."""
    if not text.strip():
        return []
    loaded = yaml.safe_load(text)
    if not isinstance(loaded, list):
        raise ValueError(f'offered_qos_profiles is not a YAML list: {text[:80]!r}')  # noqa: TRY004 (a bad value)
    return loaded


def playback_qos(profiles: Iterable[Mapping[str, Any]], depth: int = 100) -> QoSProfile:
    """The publisher QoS for replaying a topic: the recorded reliability and durability
    (best effort if the recorded offers disagree), keep-last `depth`, default deadline and liveliness."""
    offers = [qos_from_dict(p) for p in profiles]
    reliable = bool(offers) and all(p.reliability == ReliabilityPolicy.RELIABLE for p in offers)
    latched = bool(offers) and all(p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in offers)
    best_effort = bool(offers) and not reliable
    return QoSProfile(depth=depth,
                      reliability=ReliabilityPolicy.BEST_EFFORT if best_effort else ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def request_qos_for_offers(offers: Iterable[QoSProfile], depth: int = 1000) -> QoSProfile:
    """The subscription QoS a recorder uses for a topic (rosbag2's adapt_request_to_offers): reliable
    if every publisher offers reliable, transient-local if every one does, else the weaker policy."""
    offers = list(offers)
    reliable = bool(offers) and all(p.reliability == ReliabilityPolicy.RELIABLE for p in offers)
    latched = bool(offers) and all(p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in offers)
    return QoSProfile(depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)
