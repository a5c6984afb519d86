"""PartNet part names -> 3D AffordanceNet affordances, per category.

Part names are those of PartNet's hierarchy templates (``chair_seat``,
``chair_base/leg``); a key may be ``"parent/name"`` to map a name only under
that parent.  Names are matched lower-case with spaces as underscores.  Every
entry uses only affordances 3D AffordanceNet annotates for the category
(checked in the tests).  Known gaps: PartNet does not separate a mug's or
bowl's rim, so ``pour`` only appears where a ``rim``/``lip``/``mouth`` node exists.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

PartTable = Mapping[str, tuple[str, ...]]  # PartNet part name -> affordances


def _table(entries: Mapping[str, PartTable]) -> Mapping[str, PartTable]:
    return MappingProxyType({c: MappingProxyType(dict(t)) for c, t in entries.items()})


# category -> PartNet part name (or "parent/name") -> affordances.
PARTNET_AFFORDANCES: Mapping[str, PartTable] = _table(
    {
        "Bag": {
            "bag_body": ("contain", "open"),
            "handle": ("grasp", "lift"),
            "shoulder_strap": ("grasp", "lift"),
        },
        "Bed": {
            "bed_sleep_area": ("lay", "sit"),
            "mattress": ("lay", "sit"),
            "pillow": ("lay",),
            "headboard": ("support",),
            "bed_side_surface": ("support",),
            "bed_frame": ("support",),
        },
        "Bowl": {
            "container": ("contain", "wrap_grasp"),
            "body": ("contain", "wrap_grasp"),
            "containing_things": ("contain",),
            "rim": ("pour",),
        },
        "Clock": {
            "clock_body/surface": ("display",),
            "screen": ("display",),
            "face": ("display",),
            "dial": ("display",),
            "hand": ("display",),
            "surface": ("display",),
        },
        "Dishwasher": {
            "door": ("open",),
            "handle": ("open",),
            "shelf": ("support", "contain"),
            "body_interior": ("contain",),
            "frame": ("contain",),
            "top_panel": ("support",),
        },
        "Display": {"display_screen": ("display",), "screen": ("display",)},
        "Door": {
            "door": ("push", "pull"),
            "surface_board": ("push",),
            "handle": ("open", "pull"),
            "knob": ("open", "pull"),
        },
        "Earphone": {
            "earcup": ("listen",),
            "ear_pad": ("listen",),
            "earbud_unit": ("listen",),
            "head_band": ("grasp",),
            "headband": ("grasp",),
            "earbud_connector_wire": ("grasp",),
        },
        "Faucet": {"switch": ("grasp", "open"), "handle": ("grasp", "open"), "spout": ("grasp",)},
        "Hat": {"crown": ("wear",), "panel": ("wear",), "brim": ("grasp",), "visor": ("grasp",)},
        "StorageFurniture": {
            "drawer": ("contain", "open"),
            "drawer_front": ("open",),
            "cabinet_door": ("open",),
            "handle": ("open",),
            "shelf": ("contain",),
            "cabinet_frame": ("contain",),
        },
        "Keyboard": {"key": ("press",), "keyboard_key": ("press",)},
        "Knife": {"blade": ("cut", "stab"), "handle": ("grasp",), "butt": ("grasp",)},
        "Laptop": {"screen": ("display",), "keyboard": ("press",), "touchpad": ("press",)},
        "Microwave": {
            "door": ("open",),
            "handle": ("open",),
            "interior": ("contain",),
            "frame": ("contain",),
            "tray": ("support",),
            "turntable": ("support",),
            "top_panel": ("support",),
        },
        "Mug": {
            "handle": ("grasp",),
            "body": ("contain", "wrap_grasp"),
            "containing_things": ("contain",),
            "rim": ("pour",),
            "lip": ("pour",),
        },
        "Refrigerator": {
            "door": ("open",),
            "handle": ("open",),
            "body": ("contain",),
            "frame": ("contain",),
            "shelf": ("contain",),
        },
        "Chair": {
            "chair_seat": ("sit",),
            "seat_surface": ("sit",),
            "chair_back": ("support",),
            "back_surface": ("support",),
            "chair_arm": ("support",),
            "chair_head": ("support",),
            "chair_base": ("move",),
            "leg": ("move",),
            "caster": ("move",),
            "wheel": ("move",),
        },
        "Scissors": {"blade": ("cut", "stab"), "handle": ("grasp",)},
        "Table": {
            "tabletop": ("support",),
            "tabletop_surface": ("support",),
            "board": ("support",),
            "table_base": ("move",),
            "leg": ("move",),
        },
        "TrashCan": {
            "container": ("contain", "pour"),
            "container_body": ("contain", "pour"),
            "cover": ("open",),
            "lid": ("open",),
        },
        "Vase": {
            "body": ("contain", "wrap_grasp"),
            "container": ("contain", "wrap_grasp"),
            "containing_things": ("contain",),
            "rim": ("pour",),
            "mouth": ("pour",),
            "lip": ("pour",),
        },
        "Bottle": {
            "lid": ("open",),
            "cap": ("open",),
            "mouth": ("pour",),
            "neck": ("grasp", "pour"),
            "body": ("contain", "wrap_grasp"),
            "handle": ("grasp",),
        },
    }
)
