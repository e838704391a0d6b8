"""The parameter tables of docs/filter.md and docs/gwr.md are the models' own tables."""

from __future__ import annotations

import pytest

from habsom.models.registry import model_class
from tests.models import param_docs


@pytest.mark.parametrize("name", list(param_docs.PAGES))
def test_the_docs_table_is_the_code_table(name: str) -> None:
    want = param_docs.table(name)
    assert param_docs.block(name) == want, "run: python -m tests.models.param_docs"
    assert want.count("\n") == len(model_class(name).PARAMS) + 2
