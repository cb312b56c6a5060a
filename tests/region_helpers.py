"""The hopper's region problem the region tests share (the registry's hopper with the
``symhop`` law, its legs as unilateral contacts)."""

from __future__ import annotations

from typing import Any


def symhop_region(**settings: Any) -> Any:
    """:class:`certify.region.contact_map.ContactRegion` of the ``symhop`` hopper, with
    the model's default settings unless ``settings`` override them."""
    from certify.region.contact_map import ContactRegion
    from symhop.models import load_model

    return ContactRegion.of(load_model("hopper", {"controller": "symhop"}), **settings)
