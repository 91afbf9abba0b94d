"""A world document's layout scaled (world files' `scale` and `obstacle_scale` keys).

The layout of a world file is drawn at one size and `scale` multiplies it; `obstacle_scale`
multiplies the obstacles' sizes again. The document is rewritten before it is parsed, so the
parser checks the scaled values as it checks any others.
"""

from __future__ import annotations

from typing import Any


def _times(value: Any, factor: float) -> Any:
    """A number, or each number of a (nested) list, times factor; anything else as it is (the
    parser then names it)."""
    if isinstance(value, bool):
        return value
    if isinstance(value, int | float):
        return value * factor
    if isinstance(value, list):
        return [_times(v, factor) for v in value]
    return value


def _scaled_items(items: Any, keys: dict[str, float]) -> Any:
    if not isinstance(items, list):
        return items
    out = []
    for item in items:
        if isinstance(item, dict):
            item = {k: _times(v, keys[k]) if k in keys else v for k, v in item.items()}
            if isinstance(item.get("marker"), dict) and "position" in item["marker"]:
                item["marker"] = {**item["marker"],
                                  "position": _times(item["marker"]["position"], keys["at"])}
        out.append(item)
    return out


def scaled_document(d: dict[str, Any], scale: float, obstacle_scale: float) -> dict[str, Any]:
    """The world document with its layout scaled: every coordinate (walls, rooms, doorway
    centres, obstacle centres, start, goal line, explicit marker positions) times `scale`,
    obstacle sizes and radii times scale x obstacle_scale. Wall and line thicknesses, doorway
    widths and markers keep their sizes (they are the robot's scale, not the layout's)."""
    s, o = scale, scale * obstacle_scale
    out = {k: v for k, v in d.items() if k not in ("scale", "obstacle_scale")}
    out["walls"] = _scaled_items(d.get("walls"), {"from": s, "to": s})
    if "obstacles" in d:
        out["obstacles"] = _scaled_items(d["obstacles"], {"center": s, "size": o, "radius": o})
    out["rooms"] = _scaled_items(d.get("rooms"), {"polygon": s})
    out["doorways"] = _scaled_items(d.get("doorways"), {"at": s})
    if isinstance(d.get("start"), dict):
        out["start"] = {k: _times(v, s) if k in ("x", "y") else v for k, v in d["start"].items()}
    if isinstance(d.get("goal"), dict):
        goal = dict(d["goal"])
        goal["line"] = _times(goal.get("line"), s)
        if isinstance(goal.get("marker"), dict) and "position" in goal["marker"]:
            goal["marker"] = {**goal["marker"], "position": _times(goal["marker"]["position"], s)}
        out["goal"] = goal
    return out
