"""The Nomad 200's sensor rings: 16 sonars (Polaroid beams) and 16 infra-red sensors.

Numbering: sensor ``i`` points at ``i * 22.5`` degrees counter-clockwise from the robot's
heading, seen from above. So ``sonar_0`` looks straight ahead, ``sonar_4`` to the left,
``sonar_8`` backwards and ``sonar_12`` to the right (the Nomad's own convention).

The echo model (see ``docs/simulator.md`` for sources and its measured effect):

* A sonar's beam is a cone of ``beam_width_deg`` sampled by ``rays`` rays. The reading is
  the first echo: the nearest return among the rays and the point reflectors in the cone.
* A flat surface echoes a ray only if the ray meets it within the surface's critical angle of
  incidence ``theta_c`` (specular surfaces send the sound away beyond it).
* Reflectors differ in strength. A reflector of effective size ``s`` (m) is detected out to

  ``r_det(s) = min(max_range, weak_range * sqrt(s / edge_size))``

  i.e. echo amplitude ``~ s / r^2`` against a fixed detection threshold, calibrated so that a
  convex edge (a door jamb, a crack's lip: ``s = edge_size``) is heard out to ``weak_range``.
  A flat face's size is its length; a concave corner (a retro-reflector) has the size of its
  shorter face. With ``echo_model="every_edge"`` every reflector echoes out to
  ``max_range`` instead (the naive model, kept for comparison).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from habsom.io.rings import ring_angles
from habsom.sim._checks import positive
from habsom.sim.errors import SimulationParameterError

__all__ = ["EchoModel", "InfraredModel", "SonarModel", "ring_angles"]

EchoModel = Literal["aperture", "every_edge"]


@dataclass(frozen=True)
class SonarModel:
    """The sonar ring: geometry, beam, range limits, noise and echo strength.

    Parameters
    ----------
    n_sonars : int, default=16
        Sonars evenly spaced around the turret (22.5 degrees apart for 16).
    beam_width_deg : float, default=25.0
        Full width of the Polaroid beam's main lobe.
    rays : int, default=5
        Rays sampling the cone, evenly from one edge to the other (one on the axis when odd).
    min_range_m, max_range_m : float, default=0.15, 6.5
        Reading limits of the Nomad 200's sonars (6 to 255 inches). A nearer echo reads
        ``min_range_m``; no echo reads ``max_range_m``.
    noise_m : float, default=0.01
        Standard deviation of the Gaussian noise added to each echo's range.
    mount_radius_m : float, default=0.26
        Distance of the transducers from the robot's centre; readings are measured from them.
    height_m : float, default=0.70
        Height of the ring; objects lower than this are not seen.
    weak_range_m : float, default=0.5
        Range out to which a weak reflector (an edge, a small object) is detected.
    edge_size_m : float, default=0.01
        Effective size of a weak reflector (sets the scale of ``r_det(s)``).
    echo_model : {"aperture", "every_edge"}, default="aperture"
        ``"aperture"``: detection range grows with reflector size (above); ``"every_edge"``:
        every reflector echoes out to ``max_range_m``.
    """

    n_sonars: int = 16
    beam_width_deg: float = 25.0
    rays: int = 5
    min_range_m: float = 0.15
    max_range_m: float = 6.5
    noise_m: float = 0.01
    mount_radius_m: float = 0.26
    height_m: float = 0.70
    weak_range_m: float = 0.5
    edge_size_m: float = 0.01
    echo_model: EchoModel = "aperture"

    def __post_init__(self) -> None:
        for name in ("n_sonars", "rays"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise SimulationParameterError(f"{name}={v!r} must be a positive integer")
        positive("beam_width_deg", self.beam_width_deg)
        if self.beam_width_deg >= 180:
            raise SimulationParameterError(f"beam_width_deg={self.beam_width_deg!r} must be < 180")
        for name in ("min_range_m", "noise_m", "mount_radius_m", "height_m"):
            positive(name, getattr(self, name), allow_zero=True)
        for name in ("max_range_m", "weak_range_m", "edge_size_m"):
            positive(name, getattr(self, name))
        if self.min_range_m >= self.max_range_m:
            raise SimulationParameterError(
                f"min_range_m={self.min_range_m!r} must be below max_range_m={self.max_range_m!r}"
            )
        if self.echo_model not in ("aperture", "every_edge"):
            raise SimulationParameterError(
                f"echo_model={self.echo_model!r} must be 'aperture' or 'every_edge'"
            )

    @property
    def angles(self) -> NDArray[np.float64]:
        """Sonar axes relative to the heading (rad), counter-clockwise from straight ahead."""
        return ring_angles(self.n_sonars)

    @property
    def half_cone(self) -> float:
        """Half the beam width (rad)."""
        return math.radians(self.beam_width_deg) / 2.0

    @property
    def ray_offsets(self) -> NDArray[np.float64]:
        """Ray directions relative to a sonar's axis (rad), edge to edge of the cone."""
        if self.rays == 1:
            return np.zeros(1)
        return np.linspace(-self.half_cone, self.half_cone, self.rays)

    @property
    def beam(self) -> tuple[NDArray[np.float64], NDArray[np.float64], float, float, float]:
        """The ring as the ray caster takes it: ``(angles, ray_offsets, mount_radius_m,
        half_cone, height_m)``."""
        return self.angles, self.ray_offsets, self.mount_radius_m, self.half_cone, self.height_m

    def detection_range(self, size_m: float) -> float:
        """``r_det(s)``: the range (m) out to which a reflector of size ``s`` is detected."""
        if self.echo_model == "every_edge":
            return self.max_range_m
        return min(self.max_range_m, self.weak_range_m * math.sqrt(size_m / self.edge_size_m))

    def readings(
        self, first_echo: NDArray[np.float64], noise: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """Readings (m) from the first-echo distances and standard-normal draws ``noise``.

        Echoes get ``noise_m * noise`` added and are clipped to the reading limits; a sonar
        without an echo (``inf`` or beyond ``max_range_m``) reads ``max_range_m``.
        """
        echo = first_echo <= self.max_range_m
        r = np.where(echo, first_echo + self.noise_m * noise, self.max_range_m)
        return np.clip(r, self.min_range_m, self.max_range_m)


@dataclass(frozen=True)
class InfraredModel:
    """The low infra-red ring that drives the wall-following.

    Parameters
    ----------
    n_sensors : int, default=16
        Sensors evenly spaced around the base, numbered like the sonars.
    range_m : float, default=0.6
        Longest range (m, from the sensor); farther surfaces are not seen.
    height_m : float, default=0.30
        Height of the ring: a low box (taller than this, lower than the sonars) is seen.
    mount_radius_m : float, default=0.26
        Distance of the sensors from the robot's centre.

    Notes
    -----
    Each sensor is one noise-free ray that sees a surface at any angle of incidence (infra-red
    light scatters diffusely from matt surfaces); its reading is the distance to it.
    """

    n_sensors: int = 16
    range_m: float = 0.6
    height_m: float = 0.30
    mount_radius_m: float = 0.26

    def __post_init__(self) -> None:
        v = self.n_sensors
        if isinstance(v, bool) or not isinstance(v, int) or v < 4:
            raise SimulationParameterError(f"n_sensors={v!r} must be an integer >= 4")
        positive("range_m", self.range_m)
        positive("height_m", self.height_m, allow_zero=True)
        positive("mount_radius_m", self.mount_radius_m, allow_zero=True)

    @property
    def angles(self) -> NDArray[np.float64]:
        """Sensor axes relative to the heading (rad), counter-clockwise from straight ahead."""
        return ring_angles(self.n_sensors)
