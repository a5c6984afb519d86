"""The affordance and category vocabulary of 3D AffordanceNet.

Everything in affsim that names an affordance or a category goes through this
module, so that a label matrix column, a dataset file key, a synonym typed by a
user and a model's class index all mean the same thing.

* ``AFFORDANCES``: the 18 canonical affordances, in the fixed column order of
  every ``(n, 18)`` label matrix in affsim.
* ``CATEGORIES``: the 23 object categories of 3D AffordanceNet.
* ``CATEGORY_AFFORDANCES``: which affordances the dataset annotates in each
  category (the procedural library must produce every one of them).
* ``FILE_KEYS``: 3D AffordanceNet's pickle label keys (``openable``,
  ``displaY``, ...) mapped to canonical names.
* ``SYNONYMS``: open-set words for each affordance (``grab`` -> grasp,
  ``slice`` -> cut, ...), used by the open-set instruction split.
* ``SPLITS``: the object splits, ``train``, ``val`` and ``test``, of the
  datasets and of the envs' objects.

Unknown names raise ``ValueError`` listing the valid ones.
"""

from __future__ import annotations

import difflib
import re
import warnings
from collections.abc import Iterable
from types import MappingProxyType

SPLITS: tuple[str, ...] = ("train", "val", "test")

AFFORDANCES: tuple[str, ...] = (
    "grasp",
    "contain",
    "lift",
    "open",
    "lay",
    "sit",
    "support",
    "wrap_grasp",
    "pour",
    "move",
    "display",
    "push",
    "pull",
    "listen",
    "wear",
    "press",
    "cut",
    "stab",
)
NUM_AFFORDANCES = len(AFFORDANCES)
AFFORDANCE_INDEX = MappingProxyType({a: i for i, a in enumerate(AFFORDANCES)})

CATEGORIES: tuple[str, ...] = (
    "Bag",
    "Bed",
    "Bowl",
    "Clock",
    "Dishwasher",
    "Display",
    "Door",
    "Earphone",
    "Faucet",
    "Hat",
    "StorageFurniture",
    "Keyboard",
    "Knife",
    "Laptop",
    "Microwave",
    "Mug",
    "Refrigerator",
    "Chair",
    "Scissors",
    "Table",
    "TrashCan",
    "Vase",
    "Bottle",
)
NUM_CATEGORIES = len(CATEGORIES)
CATEGORY_INDEX = MappingProxyType({c: i for i, c in enumerate(CATEGORIES)})

# The affordances 3D AffordanceNet annotates per category (Deng et al., CVPR 2021,
# Table 1 / supplementary).  The procedural library must realise every entry.
CATEGORY_AFFORDANCES: MappingProxyType[str, tuple[str, ...]] = MappingProxyType(
    {
        "Bag": ("grasp", "lift", "contain", "open"),
        "Bed": ("lay", "sit", "support"),
        "Bowl": ("contain", "wrap_grasp", "pour"),
        "Clock": ("display",),
        "Dishwasher": ("open", "contain", "support"),
        "Display": ("display",),
        "Door": ("open", "push", "pull"),
        "Earphone": ("grasp", "listen"),
        "Faucet": ("grasp", "open"),
        "Hat": ("grasp", "wear"),
        "StorageFurniture": ("contain", "open"),
        "Keyboard": ("press",),
        "Knife": ("grasp", "cut", "stab"),
        "Laptop": ("display", "press"),
        "Microwave": ("open", "contain", "support"),
        "Mug": ("contain", "pour", "wrap_grasp", "grasp"),
        "Refrigerator": ("contain", "open"),
        "Chair": ("sit", "support", "move"),
        "Scissors": ("grasp", "cut", "stab"),
        "Table": ("support", "move"),
        "TrashCan": ("contain", "pour", "open"),
        "Vase": ("contain", "pour", "wrap_grasp"),
        "Bottle": ("contain", "open", "wrap_grasp", "grasp", "pour"),
    }
)

# 3D AffordanceNet's pickles key labels by these strings (sic: "displaY",
# "wrap_grasp" kept, adjectives elsewhere).  Canonical names are accepted too.
FILE_KEYS: MappingProxyType[str, str] = MappingProxyType(
    {
        "grasp": "grasp",
        "contain": "contain",
        "lift": "lift",
        "openable": "open",
        "layable": "lay",
        "sittable": "sit",
        "support": "support",
        "wrap_grasp": "wrap_grasp",
        "pourable": "pour",
        "move": "move",
        "displaY": "display",
        "pushable": "push",
        "pull": "pull",
        "listen": "listen",
        "wear": "wear",
        "press": "press",
        "cut": "cut",
        "stab": "stab",
    }
)
CANONICAL_TO_FILE_KEY = MappingProxyType({v: k for k, v in FILE_KEYS.items()})

# Open-set words: never the canonical name itself.  Questions in the open-set
# split use only these, so a model has to generalise from the word's meaning.
SYNONYMS: MappingProxyType[str, tuple[str, ...]] = MappingProxyType(
    {
        "grasp": ("grab", "hold", "grip", "clutch", "seize"),
        "contain": ("store", "fill", "keep", "put things in", "stash"),
        "lift": ("raise", "pick up", "hoist", "carry up", "heave"),
        "open": ("unlock", "unseal", "uncover", "unfasten", "unlatch"),
        "lay": ("lie down", "recline", "rest flat", "sleep on", "stretch out"),
        "sit": ("be seated", "take a seat", "perch", "settle on", "plop down"),
        "support": ("lean on", "rest against", "bear weight", "prop up", "brace"),
        "wrap_grasp": ("encircle", "clasp", "cup in the hand", "embrace", "enfold"),
        "pour": ("decant", "spill out", "tip out", "empty out", "drain"),
        "move": ("shift", "drag", "relocate", "slide along", "reposition"),
        "display": ("show", "view", "watch", "read the screen", "look at"),
        "push": ("shove", "thrust", "nudge", "propel", "force forward"),
        "pull": ("tug", "yank", "draw", "haul", "reel in"),
        "listen": ("hear", "hark", "tune in", "eavesdrop", "catch the sound"),
        "wear": ("put on", "don", "dress in", "have on", "sport"),
        "press": ("depress", "tap", "hit a key", "punch", "key in"),
        "cut": ("slice", "chop", "carve", "trim", "sever"),
        "stab": ("jab", "pierce", "poke", "puncture", "skewer"),
    }
)

_SYNONYM_TO_CANONICAL = MappingProxyType({s: a for a, words in SYNONYMS.items() for s in words})


def _unknown(kind: str, name: object, valid: Iterable[str]) -> ValueError:
    return ValueError(f"unknown {kind} {name!r}; valid {kind} names are: {', '.join(valid)}")


def canonical_affordance(name: str, *, allow_synonyms: bool = True) -> str:
    """Map any accepted spelling of an affordance to its canonical name.

    Accepts canonical names ("wrap_grasp"), 3D AffordanceNet file keys
    ("openable", "displaY"), spaced/hyphenated forms ("wrap grasp") and, when
    ``allow_synonyms`` is true, open-set synonyms ("grab", "slice").

    Raises:
        ValueError: if the name is not known; the message lists valid names.
    """
    if not isinstance(name, str):
        raise _unknown("affordance", name, AFFORDANCES)
    if name in AFFORDANCE_INDEX:
        return name
    if name in FILE_KEYS:
        return FILE_KEYS[name]
    norm = name.strip().lower().replace("-", "_").replace(" ", "_")
    if norm in ("wrapgrasp", "wrap_grasp"):
        return "wrap_grasp"
    if norm in AFFORDANCE_INDEX:
        return norm
    lowered_keys = {k.lower(): v for k, v in FILE_KEYS.items()}
    if norm in lowered_keys:
        return lowered_keys[norm]
    if allow_synonyms:
        spaced = name.strip().lower()
        if spaced in _SYNONYM_TO_CANONICAL:
            return _SYNONYM_TO_CANONICAL[spaced]
    raise _unknown("affordance", name, AFFORDANCES)


def affordance_index(name: str) -> int:
    """Column of ``name`` in an ``(n, 18)`` label matrix (file keys accepted)."""
    return AFFORDANCE_INDEX[canonical_affordance(name, allow_synonyms=False)]


def canonical_category(name: str) -> str:
    """Map a category name, case-insensitively, to its canonical spelling.

    Raises:
        ValueError: if the category is not one of the 23; the message lists them.
    """
    if isinstance(name, str):
        if name in CATEGORY_INDEX:
            return name
        lowered = {c.lower(): c for c in CATEGORIES}
        key = name.strip().lower().replace("_", "").replace(" ", "")
        if key in lowered:
            return lowered[key]
    raise _unknown("category", name, CATEGORIES)


# A category name outside the 23 (an imported object's "Kettle"): a letter, then
# letters, digits, spaces, "_" or "-", at most this many characters.
MAX_CATEGORY_NAME = 64
_NEW_CATEGORY = re.compile(r"[A-Za-z][A-Za-z0-9 _-]*")


def is_known_category(name: str) -> bool:
    """Whether ``name`` spells one of the 23 AffordanceNet categories (any case)."""
    try:
        canonical_category(name)
    except ValueError:
        return False
    return True


def object_category(name: str) -> str:
    """The category of an object: one of the 23 canonically spelt, or a new name as given.

    Imported objects may belong to categories 3D AffordanceNet does not have
    ("Kettle"); such a name is kept as written (stripped), after checking it
    is a plain name.

    Raises:
        ValueError: a name that is empty, too long or has characters other
            than letters, digits, spaces, "_" and "-" (the message quotes it).
    """
    if isinstance(name, str) and is_known_category(name):
        return canonical_category(name)
    text = name.strip() if isinstance(name, str) else name
    if (
        not isinstance(text, str)
        or len(text) > MAX_CATEGORY_NAME
        or not _NEW_CATEGORY.fullmatch(text)
    ):
        raise ValueError(
            f"category must be one of the 23 ({', '.join(CATEGORIES)}) or a new name of "
            f"1-{MAX_CATEGORY_NAME} letters, digits, spaces, '_' or '-' starting with a "
            f"letter (e.g. 'Kettle'), got {name!r}"
        )
    close = difflib.get_close_matches(
        text.lower(), [c.lower() for c in CATEGORIES], n=1, cutoff=0.8
    )
    if close:
        known = next(c for c in CATEGORIES if c.lower() == close[0])
        # a typo of a known name would silently lose that category's affordance lists
        warnings.warn(
            f"category {text!r} is taken as a new category; did you mean {known!r}? "
            f"(a new category gets no {known} affordance lists, questions or checks)",
            UserWarning,
            stacklevel=2,
        )
    return text


def category_affordances(category: str) -> tuple[str, ...]:
    """The affordances 3D AffordanceNet annotates for ``category``."""
    return CATEGORY_AFFORDANCES[canonical_category(category)]


def synonyms(affordance: str) -> tuple[str, ...]:
    """Open-set words for ``affordance`` (never the canonical word itself)."""
    return SYNONYMS[canonical_affordance(affordance, allow_synonyms=False)]


def display_name(affordance: str) -> str:
    """Human-readable form: ``wrap_grasp`` -> ``wrap grasp``."""
    return canonical_affordance(affordance, allow_synonyms=False).replace("_", " ")
