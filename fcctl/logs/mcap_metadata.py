"""The rosbag2 metadata of a stage bag (metadata.yaml, and its copy inside the MCAP file), as
rosbags' `Writer` writes it, without rosbags' per-bag cost.

rosbags builds the metadata as a dict and dumps it with ruamel.yaml's pure-Python emitter 13
times per bag (once per topic for its QoS, twice for the whole): 0.07 s of a 12 s stage's
write, most of the 0.10 s the whole write may take. `bag_metadata` builds the same dict and
`dump` writes the same bytes directly: block style, keys sorted, two spaces of indent,
sequences not indented under their key, plain scalars moved to their own line when they would
pass column 80 (the RIHS01 hashes) — ruamel's safe dumper's layout for this kind of data. A
string that is not a plain word of letters, digits and ``_./-`` (the custom_data values such as
``'4.4'`` or a failure message) is rendered by ruamel itself, at the same column, so that its
quoting and folding are ruamel's. tests/logs/test_mcap_file.py compares the result with
rosbags' own output byte for byte, failure messages included.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cache, lru_cache
from io import StringIO
from typing import Any

from rosbags.interfaces import Qos
from rosbags.rosbag2.metadata import dump_qos_v9
from ruamel.yaml import YAML

#: rosbag2 metadata version written (Jazzy's, with type description hashes).
VERSION = 9

#: The line width of ruamel's emitter (its default).
_WIDTH = 80

#: A plain word ruamel writes as it is (no quoting): these characters only, not a number
#: (first character a letter, ``_`` or ``/``), not one of YAML's words for booleans and null.
_WORD = re.compile(r"[A-Za-z_/][A-Za-z0-9_./-]*\Z")
_RESERVED = frozenset({"true", "false", "null", "yes", "no", "on", "off", "y", "n"})


@dataclass(frozen=True)
class TopicInfo:
    """One topic of the bag, as metadata.yaml lists it.

    Attributes:
        name, msgtype: topic name and message type.
        rihs01: the type description hash (``RIHS01_...``).
        qos: the offered QoS profiles.
        count: messages written.
    """

    name: str
    msgtype: str
    rihs01: str
    qos: tuple[Qos, ...]
    count: int


def bag_metadata(
    mcap_name: str,
    topics: Sequence[TopicInfo],
    start_ns: int,
    end_ns: int,
    custom_data: Mapping[str, str],
    ros_distro: str,
) -> dict[str, Any]:
    """The ``rosbag2_bagfile_information`` dict rosbags' `Writer` (version 9, MCAP storage, no
    compression mode) builds for these topics; `start_ns` and `end_ns` are the smallest and
    largest log time (rosbags' defaults 2**63 - 1 and 0 for a bag without messages)."""
    count = sum(t.count for t in topics)
    duration = {"nanoseconds": max(0, end_ns - start_ns)}
    start = {"nanoseconds_since_epoch": start_ns}
    return {
        "version": VERSION,
        "storage_identifier": "mcap",
        "relative_file_paths": [mcap_name],
        "duration": duration,
        "starting_time": start,
        "message_count": count,
        "topics_with_message_count": [
            {
                "topic_metadata": {
                    "name": t.name,
                    "type": t.msgtype,
                    "serialization_format": "cdr",
                    "offered_qos_profiles": qos_dicts(t.qos),
                    "type_description_hash": t.rihs01,
                },
                "message_count": t.count,
            }
            for t in topics
        ],
        "compression_format": "",
        "compression_mode": "",
        "files": [
            {
                "path": mcap_name,
                "starting_time": dict(start),
                "duration": dict(duration),
                "message_count": count,
            }
        ],
        "custom_data": dict(custom_data) or None,
        "ros_distro": ros_distro,
    }


def qos_dicts(qos: Sequence[Qos]) -> list[dict[str, Any]]:
    """The QoS profiles as rosbag2 version 9 lists them (rosbags' own conversion)."""
    return [dict(profile) for profile in dump_qos_v9(list(qos))]


@cache
def qos_text(qos: tuple[Qos, ...]) -> str:
    """The QoS profiles as the YAML text a channel's ``offered_qos_profiles`` metadata holds
    (rosbags: the list dumped on its own and stripped)."""
    return dump(qos_dicts(qos)).strip()


def dump(value: Any) -> str:
    """`value` (dicts with str keys, lists, str, int, bool, None) as ruamel's safe dumper
    writes it with ``default_flow_style = False``."""
    lines: list[str] = []
    if isinstance(value, dict) and value:
        _mapping(value, 0, lines, "")
    elif isinstance(value, list) and value:
        _sequence(value, 0, lines)
    else:
        return _ruamel(value)
    return "".join(lines)


def _mapping(value: dict[str, Any], indent: int, lines: list[str], first: str) -> None:
    """The block mapping at `indent`; its first line starts with `first` (``- `` of a
    sequence item) instead of the indent."""
    for k, key in enumerate(sorted(value)):
        lead = first if k == 0 and first else " " * indent
        item = value[key]
        if isinstance(item, dict) and item:
            lines.append(f"{lead}{key}:\n")
            _mapping(item, indent + 2, lines, "")
        elif isinstance(item, list) and item:
            lines.append(f"{lead}{key}:\n")
            _sequence(item, indent, lines)
        else:
            lines.append(lead + _entry(key, item, indent))


def _sequence(value: list[Any], indent: int, lines: list[str]) -> None:
    """The block sequence of a key at `indent` (its dashes at that indent, as ruamel writes)."""
    for item in value:
        text = _plain(item)
        if isinstance(item, dict) and item:
            _mapping(item, indent + 2, lines, " " * indent + "- ")
        elif text is not None and indent + 2 + len(text) <= _WIDTH:
            lines.append(f"{' ' * indent}- {text}\n")
        else:  # ruamel's rendering of the item, as the only one of a sequence at `indent`
            lines.append(_rendered("k", (item,), indent).partition("\n")[2])


def _plain(value: Any) -> str | None:
    """The text of a scalar ruamel writes as it is, wherever it stands; None for others."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str) and _WORD.match(value) and value.lower() not in _RESERVED:
        return value
    return None


def _entry(key: str, value: Any, indent: int) -> str:
    """``key: value`` for a scalar (or an empty dict or list), the key at `indent`, without
    the indent."""
    text = _plain(value)
    if text is None or not _WORD.match(key):
        if isinstance(value, dict):  # an empty mapping: not hashable, not cached
            return _rendered.__wrapped__(key, value, indent)[indent:]
        return _rendered(key, tuple(value) if isinstance(value, list) else value, indent)[indent:]
    column = indent + len(key) + 2  # after "key: "
    if column + len(text) > _WIDTH:  # ruamel: a word beyond the width goes on its own line
        return f"{key}: \n{' ' * (indent + 2)}{text}\n"
    return f"{key}: {text}\n"


@lru_cache(maxsize=256)
def _rendered(key: str, value: Any, indent: int) -> str:
    """``key: value`` as ruamel writes it with the key at column `indent` (nested in dummy
    mappings to get there), the indent included; a tuple `value` is written as a list."""
    depth = indent // 2
    document: Any = {key: list(value) if isinstance(value, tuple) else value}
    for level in range(depth):
        document = {f"d{level}": document}
    return "".join(_ruamel(document).splitlines(keepends=True)[depth:])


def _ruamel(value: Any) -> str:
    yaml = YAML(typ="safe")
    yaml.default_flow_style = False
    stream = StringIO()
    yaml.dump(value, stream)
    return stream.getvalue()
