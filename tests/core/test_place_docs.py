"""docs/place.md's parameter table is the place memory's table (``core/params.markdown``)."""

from __future__ import annotations

import re
from pathlib import Path

from habsom.core.params import markdown
from habsom.core.place import PLACE_PARAMS, PlaceParams

PAGE = Path(__file__).resolve().parents[2] / "docs" / "place.md"


def test_the_parameter_table_is_generated() -> None:
    text = PAGE.read_text(encoding="utf-8")
    m = re.search(r"<!-- parameters: place -->\n(.*?)<!-- /parameters -->", text, re.DOTALL)
    assert m is not None
    assert m.group(1) == markdown(PLACE_PARAMS, PlaceParams().to_dict())
