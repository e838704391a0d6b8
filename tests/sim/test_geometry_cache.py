"""Compiled geometry is reused while an environment lives, and the environment holds no cache."""

from __future__ import annotations

import dataclasses
import gc

from habsom.sim import geometry as G
from habsom.sim import load_environment
from habsom.sim.sensors import SonarModel


def test_environment_has_no_cache_field() -> None:
    names = {f.name for f in dataclasses.fields(load_environment("A"))}
    assert not any("cache" in n for n in names)


def test_compiled_once_per_sonar_setting_and_dropped_with_the_environment() -> None:
    env = load_environment("A")
    a = G.compile_geometry(env, SonarModel())
    assert G.compile_geometry(env, SonarModel()) is a
    b = G.compile_geometry(env, SonarModel(max_range_m=3.0))
    assert b is not a
    ident = id(env)
    assert sum(k[0] == ident for k in G._COMPILED) == 2
    del env, a, b
    gc.collect()
    assert not any(k[0] == ident for k in G._COMPILED)
