"""Body regions of the dummy models (plain names, no Drake): where a load lands."""

from __future__ import annotations

#: Regions in report order.
REGIONS: tuple[str, ...] = ("head_neck", "thorax", "abdomen", "pelvis", "arms", "legs")

_PREFIXES: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("head_neck", ("head", "neck", "upper_neck", "lower_neck")),
    ("thorax", ("rib", "sternum", "thoracic_spine")),
    ("abdomen", ("abdomen", "lumbar")),
    ("pelvis", ("pelvis",)),
    ("arms", ("upper_arm", "lower_arm", "shoulder")),
    ("legs", ("upper_leg", "lower_leg", "hip")),
)


def body_region(body_name: str) -> str:
    """The region of a dummy body (``rib_upper`` → thorax, ``abdomen_lower`` → abdomen, …).

    The thoracic spine carries the chest core and the shoulder girdle, so it is thorax; the
    SID-IIs abdominal ribs are abdomen. Unknown names raise ValueError.
    """
    for region, prefixes in _PREFIXES:
        if body_name.startswith(prefixes):
            return region
    raise ValueError(f"body {body_name!r} belongs to no known region")
