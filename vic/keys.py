"""Key paths into a scenario's TOML data, as sweeps and `vic-run run --set` name what they
change: `controller.k_avoid`, `obstacles[0].position[1]`."""

from __future__ import annotations

import re

_TOKEN = re.compile(r"([A-Za-z_][\w-]*)((?:\[\d+\])*)")


def tokens(key: str) -> list:
    """'obstacles[0].position[1]' -> ['obstacles', 0, 'position', 1]; [] if it is no key path."""
    out = []
    for part in key.split("."):
        m = _TOKEN.fullmatch(part)
        if not m:
            return []
        out.append(m.group(1))
        out += [int(i) for i in re.findall(r"\[(\d+)\]", m.group(2))]
    return out


def assign(data: dict, key: str, value) -> str:
    """Set the value at key path `key` in parsed TOML `data`; return "" or why it cannot be set.
    Missing tables on the way are created; list items must exist."""
    path = tokens(key)
    if not path:
        return "not a key path (e.g. obstacles[0].position[1] or controller.k_avoid)"
    node = data
    for k, token in enumerate(path):
        last = k == len(path) - 1
        if isinstance(token, int):
            if not isinstance(node, list):
                return f"{'.'.join(map(str, path[:k])) or 'the top level'} is not a list"
            if token >= len(node):
                return f"index {token} is out of range: the base has {len(node)}"
        elif not isinstance(node, dict):
            return f"{path[k - 1]} is not a table"
        elif not last and token not in node:
            node[token] = {} if isinstance(path[k + 1], str) else []
        if last:
            node[token] = value
        else:
            node = node[token]
    return ""
