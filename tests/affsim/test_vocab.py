import pytest

from affsim import vocab


def test_sizes_and_order() -> None:
    assert len(vocab.AFFORDANCES) == 18 and len(set(vocab.AFFORDANCES)) == 18
    assert len(vocab.CATEGORIES) == 23 and len(set(vocab.CATEGORIES)) == 23
    assert vocab.AFFORDANCES[0] == "grasp" and vocab.AFFORDANCES[-1] == "stab"
    assert vocab.affordance_index("wrap_grasp") == 7


def test_every_category_has_known_affordances() -> None:
    assert set(vocab.CATEGORY_AFFORDANCES) == set(vocab.CATEGORIES)
    used = set()
    for cat, affs in vocab.CATEGORY_AFFORDANCES.items():
        assert affs, cat
        assert set(affs) <= set(vocab.AFFORDANCES), cat
        used |= set(affs)
    assert used == set(vocab.AFFORDANCES), "every affordance appears in some category"


@pytest.mark.parametrize(
    ("key", "canonical"),
    [
        ("openable", "open"),
        ("layable", "lay"),
        ("sittable", "sit"),
        ("pourable", "pour"),
        ("pushable", "push"),
        ("displaY", "display"),
        ("wrap_grasp", "wrap_grasp"),
        ("wrapgrasp", "wrap_grasp"),
        ("Wrap Grasp", "wrap_grasp"),
    ],
)
def test_file_keys_map_to_canonical(key: str, canonical: str) -> None:
    assert vocab.canonical_affordance(key) == canonical


def test_file_keys_cover_all_affordances_and_round_trip() -> None:
    assert set(vocab.FILE_KEYS.values()) == set(vocab.AFFORDANCES)
    for a in vocab.AFFORDANCES:
        assert vocab.FILE_KEYS[vocab.CANONICAL_TO_FILE_KEY[a]] == a


@pytest.mark.parametrize(
    ("word", "canonical"),
    [("grab", "grasp"), ("slice", "cut"), ("jab", "stab"), ("hear", "listen")],
)
def test_synonyms(word: str, canonical: str) -> None:
    assert vocab.canonical_affordance(word) == canonical
    with pytest.raises(ValueError):
        vocab.canonical_affordance(word, allow_synonyms=False)


def test_synonyms_are_open_set_words() -> None:
    seen = {}
    for a in vocab.AFFORDANCES:
        words = vocab.synonyms(a)
        assert len(words) >= 3, a
        for w in words:
            clash = [c for c in vocab.AFFORDANCES if c.replace("_", " ") in w.split() or c == w]
            assert not clash, f"synonym {w!r} of {a} contains the canonical word(s) {clash}"
            assert w not in seen, f"{w!r} is a synonym of both {seen.get(w)} and {a}"
            seen[w] = a


def test_unknown_names_list_valid_ones() -> None:
    with pytest.raises(ValueError, match="valid affordance names are: grasp, contain"):
        vocab.canonical_affordance("fly")
    with pytest.raises(ValueError, match="valid category names are: Bag, Bed"):
        vocab.canonical_category("Spaceship")
    with pytest.raises(ValueError, match="unknown affordance"):
        vocab.canonical_affordance(3)  # type: ignore[arg-type]


def test_category_lookup_is_case_insensitive() -> None:
    assert vocab.canonical_category("storage furniture") == "StorageFurniture"
    assert vocab.canonical_category("trashcan") == "TrashCan"
    assert vocab.category_affordances("mug") == ("contain", "pour", "wrap_grasp", "grasp")
    assert vocab.display_name("wrap_grasp") == "wrap grasp"


def test_a_near_miss_of_a_known_category_warns() -> None:
    with pytest.warns(UserWarning, match="did you mean 'Mug'"):
        assert vocab.object_category("Mugs") == "Mugs"
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert vocab.object_category("Kettle") == "Kettle"  # far from every known name
        assert vocab.object_category("mug") == "Mug"
