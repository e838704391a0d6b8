"""Noise-free geometry of the sensor rings against hand-built scenes."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.typing import NDArray

from habsom.sim import InfraredModel, SonarModel
from habsom.sim import _raycast as K
from habsom.sim.geometry import compile_geometry
from tests.sim.scenes import corner_scene, edge_scene, wall_scene

R = 0.26  # transducers' distance from the centre


def first_echo(
    env_seg: tuple[NDArray[np.float64], NDArray[np.float64]],
    model: SonarModel,
    x: float,
    y: float,
    h: float,
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    seg, pts = env_seg
    r = np.empty(model.n_sonars)
    f = np.empty(model.n_sonars, dtype=np.int64)
    K.sonar_ring(
        x,
        y,
        h,
        seg,
        pts,
        model.angles,
        model.ray_offsets,
        model.mount_radius_m,
        model.half_cone,
        model.height_m,
        r,
        f,
    )
    return r, f


def test_sonar_scans_is_sonar_ring_pose_by_pose() -> None:
    """The batched kernel reads each pose as the one-pose kernel does, to the bit."""
    m = SonarModel(noise_m=0.0)
    seg, pts = arrays(corner_scene(), m)
    poses = np.array([[1.0, 0.8, 3.5], [0.5, 1.5, 4.0], [2.0, 0.6, -2.5]])
    r = np.empty((3, m.n_sonars))
    f = np.empty((3, m.n_sonars), dtype=np.int64)
    K.sonar_scans(poses, seg, pts, m.beam, r, f)
    for i, (x, y, h) in enumerate(poses):
        one_r, one_f = first_echo((seg, pts), m, x, y, h)
        assert r[i].tobytes() == one_r.tobytes()
        assert (f[i] == one_f).all()
    assert np.isfinite(r).sum() >= 3  # the corner's walls echo


def arrays(env: object, model: SonarModel) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    g = compile_geometry(env, model)  # type: ignore[arg-type]
    return g.seg, g.pts


@settings(max_examples=60, deadline=None)
@given(
    d=st.floats(0.3, 6.0),
    x=st.floats(-20.0, 20.0),
    sonar=st.integers(0, 15),
)
def test_head_on_wall_reads_true_distance(d: float, x: float, sonar: int) -> None:
    model = SonarModel(noise_m=0.0)
    arr = arrays(wall_scene(), model)
    # turn the robot so that `sonar` points straight down at the wall y = 0
    h = -math.pi / 2 - model.angles[sonar]
    r, f = first_echo(arr, model, x, d, h)
    assert abs(r[sonar] - (d - R)) < 1e-9
    assert f[sonar] == -1
    reading = model.readings(r, np.zeros(16))
    if d - R >= model.min_range_m:
        assert abs(reading[sonar] - (d - R)) < 1e-9


@settings(max_examples=60, deadline=None)
@given(incidence=st.floats(0.0, 80.0), crit=st.floats(5.0, 60.0))
def test_single_ray_echoes_only_within_critical_angle(incidence: float, crit: float) -> None:
    if abs(incidence - crit) < 1e-6:
        return
    model = SonarModel(rays=1, noise_m=0.0, edge_size_m=1.0)  # the wall is strong at any range
    arr = arrays(wall_scene(crit), model)
    h = -math.pi / 2 - math.radians(incidence)  # sonar_0 meets the wall at `incidence`
    r, _ = first_echo(arr, model, 0.0, 1.0, h)
    lateral = 1.0 - R * math.cos(math.radians(incidence))
    if incidence < crit:
        assert r[0] == pytest.approx(lateral / math.cos(math.radians(incidence)), abs=1e-9)
    else:
        assert r[0] == math.inf  # a grazing ray glances off and never returns


def test_grazing_sonar_beam_returns_nothing() -> None:
    model = SonarModel(noise_m=0.0)
    arr = arrays(wall_scene(25.0), model)
    # the beam axis 45 degrees from the normal: every ray (32.5..57.5 deg) is beyond 25 deg
    r, _ = first_echo(arr, model, 0.0, 0.6, -math.pi / 2 + math.radians(45.0))
    assert r[0] == math.inf
    assert model.readings(r, np.zeros(16))[0] == model.max_range_m


def test_low_box_invisible_to_sonars_but_stops_infrared() -> None:
    model = SonarModel(noise_m=0.0)
    env = wall_scene(box=True)
    arr = arrays(env, model)
    h = -math.pi / 2  # sonar_0 and infra-red 0 face the wall through the box
    r, f = first_echo(arr, model, 0.0, 1.5, h)
    assert abs(r[0] - (1.5 - R)) < 1e-9  # the sonar hears the wall behind the box
    assert f[0] == -1
    ir_model = InfraredModel(range_m=1.5)
    ir = np.empty(16)
    K.ray_ring(
        0.0,
        1.5,
        h,
        arrays(env, model)[0],
        ir_model.angles,
        R,
        ir_model.height_m,
        ir_model.range_m,
        ir,
    )
    assert abs(ir[0] - (1.5 - 0.6 - R)) < 1e-9  # the infra-red ring sees the box face
    # the body collides with the box, whatever its height
    assert K.clearance(0.0, 0.75, arr[0]) == pytest.approx(0.15)


def test_concave_corner_is_a_retro_reflector() -> None:
    model = SonarModel(noise_m=0.0)
    arr = arrays(corner_scene(), model)
    # 2 m out along the corner's bisector, sonar_0 looking at the corner: both walls are met
    # at 45 degrees (beyond the 20-degree critical angle), yet the corner echoes
    x = y = 2.0 / math.sqrt(2)
    r, _ = first_echo(arr, model, x, y, -3 * math.pi / 4)
    assert r[0] == pytest.approx(2.0 - R, abs=1e-9)


def test_convex_edge_is_weak() -> None:
    model = SonarModel(noise_m=0.0)
    arr = arrays(edge_scene(), model)
    for dist, heard in ((0.45, True), (0.6, False), (2.0, False)):
        # looking at the edge from 45 degrees outside it, both faces beyond the critical angle
        x = y = (dist + R) / math.sqrt(2)
        r, _ = first_echo(arr, model, x, y, -3 * math.pi / 4)
        assert (r[0] == pytest.approx(dist, abs=1e-9)) if heard else r[0] == math.inf
    naive = SonarModel(noise_m=0.0, echo_model="every_edge")
    r, _ = first_echo(arrays(edge_scene(), naive), naive, 1.6, 1.6, -3 * math.pi / 4)
    assert r[0] == pytest.approx(math.hypot(1.6, 1.6) - R, abs=1e-9)


def test_detection_range_grows_with_size() -> None:
    m = SonarModel()
    assert m.detection_range(m.edge_size_m) == pytest.approx(m.weak_range_m)
    sizes = [0.01, 0.05, 0.15, 0.9, 5.0]
    ranges = [m.detection_range(s) for s in sizes]
    assert ranges == sorted(ranges)
    assert ranges[-1] == m.max_range_m


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    x=st.floats(-1.0, 1.0),
    y=st.floats(-1.0, 1.0),
    h=st.floats(-math.pi, math.pi),
)
def test_ray_ring_matches_shapely(seed: int, x: float, y: float, h: float) -> None:
    """The compiled first hit equals shapely's nearest intersection (random segments)."""
    shapely = pytest.importorskip("shapely")
    from shapely.geometry import LineString, Point

    rng = np.random.default_rng(seed)
    a = rng.uniform(-4, 4, (12, 2))
    b = a + rng.uniform(-2, 2, (12, 2))
    seg = np.zeros((12, 10))
    seg[:, 0:2], seg[:, 2:4] = a, b
    seg[:, 8] = 1.0
    angles = np.arange(16) * (2 * math.pi / 16)
    out = np.empty(16)
    K.ray_ring(x, y, h, seg, angles, 0.0, 0.5, 100.0, out)
    lines = [LineString([tuple(p), tuple(q)]) for p, q in zip(a, b, strict=True)]
    for s in range(16):
        d = (math.cos(h + angles[s]), math.sin(h + angles[s]))
        ray = LineString([(x, y), (x + 50 * d[0], y + 50 * d[1])])
        best = math.inf
        for line in lines:
            hit = ray.intersection(line)
            if hit.is_empty:
                continue
            best = min(best, Point(x, y).distance(hit))
        if best > 1e-9:
            assert out[s] == pytest.approx(best, abs=1e-7) or (
                best == math.inf and out[s] == math.inf
            )
    del shapely
