"""The procedural library as a table: categories, parts, affordances, sizes.

Used by ``affsim objects`` and to write the README's part-to-affordance tables.
"""

from __future__ import annotations

from dataclasses import dataclass

from affsim import vocab
from affsim.objects import family


@dataclass(frozen=True)
class CatalogRow:
    """One part of one family.

    Attributes:
        category: canonical category.
        part: part name.
        affordances: what the part carries, in vocab order.
        material: the part's material.
        description: a few words about the part.
    """

    category: str
    part: str
    affordances: tuple[str, ...]
    material: str
    description: str


def catalog(categories: tuple[str, ...] = vocab.CATEGORIES) -> list[CatalogRow]:
    """Every (category, part) row of the procedural library."""
    rows = []
    for cat in categories:
        fam = family(cat)
        for name, spec in fam.parts.items():
            affs = tuple(a for a in vocab.AFFORDANCES if a in spec.affordances)
            rows.append(CatalogRow(fam.category, name, affs, spec.material, spec.description))
    return rows


def format_text(categories: tuple[str, ...] = vocab.CATEGORIES) -> str:
    """Plain-text listing for the terminal."""
    lines = []
    for cat in categories:
        fam = family(cat)
        lo, hi = fam.size_range
        lines.append(
            f"{fam.category}  ({lo * 100:.0f}-{hi * 100:.0f} cm; {len(fam.variants)} variants)"
        )
        lines.append(f"  affordances: {', '.join(vocab.category_affordances(cat))}")
        for row in catalog((cat,)):
            affs = ", ".join(row.affordances) or "-"
            lines.append(f"    {row.part:<14} {affs:<28} {row.material}")
    return "\n".join(lines)


def format_markdown(categories: tuple[str, ...] = vocab.CATEGORIES) -> str:
    """One Markdown table of every family's parts, for the README."""
    lines = [
        "| category | size (largest extent) | part | affordances | material |",
        "|---|---|---|---|---|",
    ]
    for cat in categories:
        fam = family(cat)
        lo, hi = fam.size_range
        for k, row in enumerate(catalog((cat,))):
            head = f"**{fam.category}** | {lo * 100:.0f}-{hi * 100:.0f} cm" if k == 0 else " | "
            lines.append(
                f"| {head} | {row.part} | {', '.join(row.affordances) or '-'} | {row.material} |"
            )
    return "\n".join(lines)


def format_variants(categories: tuple[str, ...] = vocab.CATEGORIES) -> str:
    """Markdown bullet list: each family's description and structural variants."""
    lines = []
    for cat in categories:
        fam = family(cat)
        lines.append(
            f"- **{fam.category}**: {fam.description}. Variants: {', '.join(fam.variants)}."
        )
    return "\n".join(lines)


def format_instruction_counts(categories: tuple[str, ...] = vocab.CATEGORIES) -> str:
    """Markdown table: how many instructions each (category, affordance) pair has per split."""
    from affsim import instructions as ins

    lines = [
        "| category | affordance | reasoning (train) | paraphrase (held out) | open-set | templates (train) |",
        "|---|---|---:|---:|---:|---:|",
    ]
    for cat in categories:
        for aff in vocab.category_affordances(cat):
            n_r = len(ins.instructions(cat, aff, "train", "reasoning"))
            n_p = len(ins.instructions(cat, aff, "paraphrase", "reasoning"))
            n_o = len(ins.instructions(cat, aff, "open", "both"))
            n_t = len(ins.instructions(cat, aff, "train", "template"))
            lines.append(f"| {cat} | {aff} | {n_r} | {n_p} | {n_o} | {n_t} |")
    return "\n".join(lines)
