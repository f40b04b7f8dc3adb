"""A small TOML writer for the property-based tests (values: bool, int, float incl.
NaN/Inf, str, lists, tables as inline tables); shared by both fuzz suites."""

from __future__ import annotations

import json
import math
import re

__all__ = ["toml_key", "toml_text", "toml_value"]


def toml_value(value) -> str:
    """One TOML value."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        return ("inf" if value > 0 else "-inf") if math.isinf(value) else repr(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    return "{" + ", ".join(f"{toml_key(k)} = {toml_value(v)}" for k, v in value.items()) + "}"


def toml_key(key: str) -> str:
    """A bare key where TOML allows one, else a quoted key."""
    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else json.dumps(key)


def toml_text(data: dict) -> str:
    """A document: one ``[section]`` per table, other top-level values as keys."""
    lines = []
    for section, table in data.items():
        if not isinstance(table, dict):
            lines.append(f"{toml_key(section)} = {toml_value(table)}")
            continue
        lines.append(f"[{toml_key(section)}]")
        lines += [f"{toml_key(k)} = {toml_value(v)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"
