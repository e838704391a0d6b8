"""A seed that is not a whole number of 0 or more is refused by name, by every model."""

from __future__ import annotations

import numpy as np
import pytest

from habsom import NoveltyFilter
from habsom.core.seeds import generator
from habsom.errors import ParameterError
from habsom.models.gwr import GrowingNoveltyFilter


@pytest.mark.parametrize("seed", [-1, 1.5, "3", True])
@pytest.mark.parametrize("cls", [NoveltyFilter, GrowingNoveltyFilter])
def test_a_bad_seed_is_a_parameter_error(cls: type, seed: object) -> None:
    with pytest.raises(ParameterError, match=r"seed=.* must be a whole number, 0 or more"):
        cls(4, seed=seed)


def test_a_seed_and_a_generator_give_the_same_numbers() -> None:
    assert generator(7).random() == np.random.default_rng(7).random()
    g = np.random.default_rng(1)
    assert generator(g) is g
    assert generator(np.int64(3)).random() == np.random.default_rng(3).random()
