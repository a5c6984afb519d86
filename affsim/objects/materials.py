"""Densities of the materials parts are made of (kg/m^3).

Values are typical handbook figures; a part's mass is its convex pieces'
volume times its material's density.
"""

from __future__ import annotations

from types import MappingProxyType

DENSITY: MappingProxyType[str, float] = MappingProxyType(
    {
        "ceramic": 2400.0,  # stoneware mugs, vases, bowls
        "glass": 2500.0,
        "steel": 7850.0,  # knife blades, scissors blades, faucets
        "aluminium": 2700.0,
        "brass": 8500.0,
        "plastic": 1050.0,  # ABS/PP housings, handles
        "rubber": 1100.0,
        "wood": 650.0,  # furniture, doors
        "mdf": 750.0,  # cabinet carcasses
        "foam": 60.0,  # mattresses, cushions
        "fabric": 300.0,  # hats, bags: a felted shell, not the fibre density
        "leather": 860.0,
        "electronics": 1800.0,  # screen panels, keyboards
    }
)


def density(material: str) -> float:
    """Density of ``material`` in kg/m^3.

    Raises:
        ValueError: for an unknown material, listing the known ones.
    """
    try:
        return DENSITY[material]
    except KeyError:
        raise ValueError(
            f"unknown material {material!r}; known materials: {', '.join(DENSITY)}"
        ) from None
