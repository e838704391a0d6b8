"""Novelty at this place: a place memory beside any model, in the paper's own habituation.

Every model's readout asks "have I seen a scan like this anywhere?". A robot that patrols a
known route also needs "is this what I usually see *here*?": a door that was open and is now
closed looks like every other closed door, and a box taken away leaves a wall like the rest
of the corridor. :class:`PlaceMemory` answers it from the model's winners alone (the model
contract: ``model.trace`` gives each scan's winner, read before the update), so it sits
beside the SOM and the GWR alike.

Place keys
----------
A key says where the robot is, from what it already publishes, without labels:

``kind="distance"``
    the distance along the route in metres (repeated passes of a corridor: the distance
    since the start of the pass), one float a scan;
``kind="pose"``
    a pose ``(x, y, heading)`` in metres and radians (odometry, a localised robot's pose),
    for robots that loop.

A key is quantised into a *place* by the tolerance: the bin ``floor(d / tolerance)`` (for a
pose, ``floor(x / tolerance)``, ``floor(y / tolerance)`` and the heading's bin of
``2 pi / floor(2 pi / heading_tolerance)`` radians, wrapping). A scan learns at its own
place; it *reads* every place within one bin of its own (3 places of a route, 27 of a pose),
so that drift of a fraction of a bin, or a scan on a bin's edge, does not make everything
novel.

The tolerance is a parameter, or ``"auto"``: set without labels from the first
``calibration`` learning scans, as :data:`TOLERANCE_SCANS` times the median distance between
consecutive keys that moved (for a pose, in ``x, y``), at least :data:`MIN_TOLERANCE`;
:data:`FALLBACK_TOLERANCE` when no key moved. Learning scans presented before it is set read
fully novel and are held; once it is set they are learned, in order, as they would have
been (:attr:`PlaceMemory.pending`).

The synapses
------------
Per (place, unit), a habituating synapse in Stanley's dynamics (:mod:`habsom.core.habituation`,
the models' update, :func:`~habsom.core.habituation.habituate` with no neighbours): at each
learning scan the winner's synapse at the scan's place is stimulated (``S = 1``,
``tau_winner``), and with ``forget`` every other unit's synapse at that place recovers
(``tau_recover``); places the scan is not at keep their values. Each scan reads, before its
update (:class:`PlaceTrace`):

``novelty`` (the ``place`` readout)
    the winner's efficacy novelty (:func:`~habsom.core.readout.efficacy_novelty`: 1 at rest,
    0 fully habituated), the least over the places read: a unit that never won *here* reads
    1, and so does a place never visited;
``smoothed``
    ``novelty`` averaged over the last ``smooth`` scans read (this one included, oldest
    first), restarting where the key jumps by more than two tolerances from the scan before
    (a new pass, a relocalisation): a change at a place persists over the scans that see
    it, a winner that is rare here by chance does not. Every scan read advances it,
    learning or not (the synapses change only when learning);
``familiar``
    the same of the most habituated synapse of those places, any unit: how well the place
    is known;
``missing``
    ``novelty * (1 - familiar)``: the place has a unit it knows well, and the winner is not
    it. A change of what is missing here (the usual winner stopped winning) reads high; a
    place never visited reads 0 (nothing known is missing).

Memory
------
The memory holds at most ``budget // n_units`` places (dense arrays of that many rows of
``n_units`` synapses, sized and checked with :func:`~habsom.core.memory.check_memory` when
the memory is made). When every place is taken, a new place takes the slot of the least
recently learned place, whose synapses restart at rest (:attr:`PlaceMemory.evicted` counts
them). The default budget, :data:`DEFAULT_BUDGET` synapses (32 MiB), holds 41,943 places of a
10 x 10 map (a 10 km route at a 0.25 m tolerance; 16.8 km at 0.4 m) or 4,194 of a GWR of 1,000 nodes.

A GWR recycles the id of a removed node; the recycled id keeps the place synapses of its
former holder until they recover.
"""

from __future__ import annotations

import itertools
import math
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from habsom.core._place_kernels import run_places
from habsom.core.habituation import HABITUATION_PARAMS, HabituationParams, check_efficacy_range
from habsom.core.inputs import as_float
from habsom.core.memory import check_memory
from habsom.core.params import Interval, Options, Param, Table, check
from habsom.errors import InputError, ParameterError, StateFileError

__all__ = [
    "DEFAULT_BUDGET",
    "FALLBACK_TOLERANCE",
    "MIN_TOLERANCE",
    "PLACE_KINDS",
    "PLACE_LIMIT",
    "PLACE_PARAMS",
    "TOLERANCE_SCANS",
    "PlaceMemory",
    "PlaceParams",
    "PlaceStateError",
    "PlaceTrace",
    "auto_tolerance",
    "unit_count",
]

PlaceKind = Literal["distance", "pose"]
PLACE_KINDS: tuple[PlaceKind, ...] = ("distance", "pose")
#: Synapses (places x units) a memory holds by default: 2**22 float64, 32 MiB.
DEFAULT_BUDGET = 1 << 22
#: An automatic tolerance is this many times the median spacing of consecutive keys.
TOLERANCE_SCANS = 4.0
#: The smallest tolerance (m), automatic or given.
MIN_TOLERANCE = 1e-6
#: The automatic tolerance (m) when no key of the calibration moved.
FALLBACK_TOLERANCE = 0.4
#: Largest magnitude of a place key (m): its bin stays an exact integer.
PLACE_LIMIT = 1e9
_TWO_PI = 2.0 * math.pi


class PlaceStateError(StateFileError):
    """A state file's place section cannot be read: malformed, inconsistent or hostile."""


#: The place memory's parameters (defaults: the fields of :class:`PlaceParams`).
PLACE_PARAMS: Table = (
    Param(
        "kind",
        "place key: distance along the route, or pose (x, y, heading)",
        (Options(PLACE_KINDS),),
        fixed=True,
    ),
    Param(
        "tolerance",
        "size of a place (m); 'auto': from the spacing of the first learning scans",
        (Interval(float, MIN_TOLERANCE, PLACE_LIMIT), Options(("auto",))),
        fixed=True,
    ),
    Param(
        "heading_tolerance",
        "size of a pose's heading bin (radians)",
        (Interval(float, 0.01, math.pi),),
        fixed=True,
    ),
    Param(
        "calibration",
        "learning scans an automatic tolerance is set from",
        (Interval(int, 2, 10**6),),
        fixed=True,
    ),
    Param(
        "smooth",
        "scans the place readout is averaged over (this one and those before)",
        (Interval(int, 1, 1000),),
        fixed=True,
    ),
    Param(
        "budget",
        "synapses held, places x units (a new place then evicts the least recent)",
        (Interval(int, 1, 1 << 40),),
        fixed=True,
    ),
    *(p for p in HABITUATION_PARAMS if p.name != "tau_neighbour"),
)


@dataclass(frozen=True)
class PlaceParams:
    """The place memory's parameters (module docstring).

    Parameters
    ----------
    kind : {"distance", "pose"}, default="distance"
    tolerance : float or "auto", default="auto"
        Size of a place in metres; ``"auto"``: :data:`TOLERANCE_SCANS` times the median
        spacing of the first ``calibration`` learning scans' keys.
    heading_tolerance : float, default=pi/4
        Size of a pose's heading bin (radians; rounded so that bins tile the circle).
    calibration : int, default=32
        Learning scans an automatic tolerance is set from.
    smooth : int, default=3
        Scans the ``smoothed`` place readout is averaged over.
    budget : int, default=2**22
        Synapses held (places x units).
    alpha, y0, tau_winner, tau_recover : float
        Stanley's constants (:class:`~habsom.core.habituation.HabituationParams`' defaults).
    """

    kind: PlaceKind = "distance"
    tolerance: float | Literal["auto"] = "auto"
    heading_tolerance: float = math.pi / 4
    calibration: int = 32
    smooth: int = 3
    budget: int = DEFAULT_BUDGET
    alpha: float = HabituationParams.alpha
    y0: float = HabituationParams.y0
    tau_winner: float = HabituationParams.tau_winner
    tau_recover: float = HabituationParams.tau_recover

    def __post_init__(self) -> None:
        check(self, PLACE_PARAMS)
        HabituationParams(
            alpha=self.alpha, y0=self.y0, tau_winner=self.tau_winner, tau_recover=self.tau_recover
        )
        check_efficacy_range(self.alpha, self.y0)

    @property
    def key_dim(self) -> int:
        """Numbers in a key: 1 (distance) or 3 (pose)."""
        return 1 if self.kind == "distance" else 3

    @property
    def heading_bins(self) -> int:
        """Heading bins of a pose: ``floor(2 pi / heading_tolerance)``, at least 1."""
        return max(1, math.floor(_TWO_PI / self.heading_tolerance))

    @property
    def floor(self) -> float:
        """``y0 - 1/alpha``: a fully habituated synapse."""
        return self.y0 - 1.0 / self.alpha

    def habituation(self) -> NDArray[np.float64]:
        """``[alpha, y0, tau_winner, tau_recover]`` for the kernel."""
        return np.array([self.alpha, self.y0, self.tau_winner, self.tau_recover])

    def to_dict(self) -> dict[str, Any]:
        """The parameters as a JSON-able dict (a state file's metadata)."""
        return asdict(self)


@dataclass(frozen=True)
class PlaceTrace:
    """The place readouts of each scan of a batch, read before any update (module docstring).

    Attributes
    ----------
    novelty : ndarray of float64, shape (n,)
        The ``place`` readout: the winner's efficacy novelty here, in ``[0, 1]``.
    familiar : ndarray of float64, shape (n,)
        The efficacy novelty of the place's most habituated synapse, in ``[0, 1]``.
    smoothed : ndarray of float64, shape (n,)
        ``novelty`` averaged over the last ``smooth`` scans of the run.
    """

    novelty: NDArray[np.float64]
    familiar: NDArray[np.float64]
    smoothed: NDArray[np.float64]

    @property
    def missing(self) -> NDArray[np.float64]:
        """``novelty * (1 - familiar)``: something well known here did not win."""
        return np.asarray(self.novelty * (1.0 - self.familiar), dtype=np.float64)


def unit_count(model: Any) -> int:
    """The number of unit ids a model's winners take (``n_units``; a map's ``rows * cols``;
    a network's ``max_nodes``); :class:`~habsom.errors.ParameterError` when it says none."""
    n = getattr(model, "n_units", None)
    if n is None and hasattr(model, "rows") and hasattr(model, "cols"):
        n = int(model.rows) * int(model.cols)
    if n is None:
        n = getattr(getattr(model, "params", None), "max_nodes", None)
    if n is None:
        raise ParameterError(
            f"a {type(model).__name__} says nothing of how many units it has: give n_units"
        )
    return int(n)


def auto_tolerance(keys: NDArray[np.float64]) -> float:
    """:data:`TOLERANCE_SCANS` times the median positive spacing of consecutive keys (for a
    pose, of ``x, y``), at least :data:`MIN_TOLERANCE`; :data:`FALLBACK_TOLERANCE` when no
    key moved.

    >>> auto_tolerance(np.arange(0.0, 10.0, 0.1)[:, None])
    0.4
    """
    xy = keys[:, :2] if keys.shape[1] == 3 else keys[:, :1]
    step = np.sqrt((np.diff(xy, axis=0) ** 2).sum(axis=1)) if len(xy) > 1 else np.zeros(0)
    moved = step[step > 0]
    if not moved.size:
        return FALLBACK_TOLERANCE
    return max(round(float(TOLERANCE_SCANS * np.median(moved)), 12), MIN_TOLERANCE)


@dataclass
class _Pending:
    """Learning scans held until an automatic tolerance is set."""

    winners: list[int] = field(default_factory=list)
    keys: list[NDArray[np.float64]] = field(default_factory=list)
    forget: list[bool] = field(default_factory=list)


class PlaceMemory:
    """Per (place, unit) a habituating synapse: what usually wins *here* (module docstring).

    Parameters
    ----------
    n_units : int
        The number of unit ids the model's winners take (:func:`unit_count`).
    **params
        :class:`PlaceParams`.

    Raises
    ------
    ParameterError
        A parameter outside what :data:`PLACE_PARAMS` accepts, or a budget below one place.
    CapacityError
        The budget asks for more memory than this machine can give.

    Examples
    --------
    >>> mem = PlaceMemory(4, tolerance=0.5)
    >>> mem.process([1, 1, 1], [0.0, 0.1, 0.2]).novelty.round(3).tolist()
    [1.0, 0.685, 0.469]
    >>> mem.process([2], [0.1], learn=False).novelty.tolist()  # never won here
    [1.0]
    >>> mem.process([1], [5.0], learn=False).novelty.tolist()  # a place never visited
    [1.0]
    """

    def __init__(self, n_units: int, **params: Any) -> None:
        p = PlaceParams(**params)
        if isinstance(n_units, bool) or not isinstance(n_units, (int, np.integer)) or n_units < 1:
            raise ParameterError(f"n_units={n_units!r} must be a positive integer")
        self._init(p, int(n_units))

    def _init(self, p: PlaceParams, n_units: int) -> None:
        max_places = p.budget // n_units
        if max_places < 1:
            raise ParameterError(
                f"budget={p.budget} holds no place of n_units={n_units} synapses: raise it"
            )
        check_memory(
            f"a place memory of budget={p.budget} (places x units), n_units={n_units}",
            max_places * (n_units * 8 + p.key_dim * 8 + 8),
        )
        self._p = p
        self.n_units = n_units
        self.max_places = max_places
        self._y = np.full((max_places, n_units), p.y0)
        self._keys = np.zeros((max_places, p.key_dim), dtype=np.int64)
        self._visit = np.full(max_places, -1, dtype=np.int64)
        self._slots: OrderedDict[tuple[int, ...], int] = OrderedDict()
        self._tol: float | None = None if p.tolerance == "auto" else float(p.tolerance)
        self._clock = 0
        self.evicted = 0
        self._pending = _Pending()
        self._ring: list[float] = []
        self._last: NDArray[np.float64] | None = None

    @classmethod
    def for_model(cls, model: Any, **params: Any) -> PlaceMemory:
        """A memory for ``model``'s units (:func:`unit_count`)."""
        return cls(unit_count(model), **params)

    # ------------------------------------------------------------------ properties
    @property
    def params(self) -> PlaceParams:
        """The parameters (frozen)."""
        return self._p

    @property
    def tolerance(self) -> float | None:
        """The size of a place now; ``None`` while an automatic one is not yet set."""
        return self._tol

    @property
    def n_places(self) -> int:
        """Places held."""
        return len(self._slots)

    @property
    def pending(self) -> int:
        """Learning scans held until an automatic tolerance is set."""
        return len(self._pending.winners)

    @property
    def nbytes(self) -> int:
        """Bytes of the memory's arrays (sized when it was made)."""
        return int(self._y.nbytes + self._keys.nbytes + self._visit.nbytes)

    def efficacy(self, place: ArrayLike) -> NDArray[np.float64] | None:
        """A copy of the synapses of the place a key falls in; ``None`` if not held."""
        if self._tol is None:
            return None
        key = self._bins(self.check_places(np.asarray(place, dtype=np.float64)[None], 1))[0]
        slot = self._slots.get(tuple(int(v) for v in key))
        return None if slot is None else self._y[slot].copy()

    # ------------------------------------------------------------------ input
    def check_winners(self, winners: ArrayLike, n: int | None = None) -> NDArray[np.int64]:
        """``winners`` as unit ids in ``[0, n_units)``, 1-d (of length ``n``), else
        :class:`~habsom.errors.InputError`."""
        w = np.asarray(winners)
        if w.ndim != 1 or (w.dtype.kind not in "iu" and not (w.size == 0 and w.dtype.kind == "f")):
            raise InputError(f"winners must be a 1-d array of unit ids, got {w.dtype} {w.shape}")
        if n is not None and len(w) != n:
            raise InputError(f"winners has {len(w)} entries, the places {n}")
        bad = (w < 0) | (w >= self.n_units)
        if bad.any():
            raise InputError(
                f"winner {int(w[np.argmax(bad)])} is not a unit id in [0, {self.n_units})"
            )
        return np.ascontiguousarray(w, dtype=np.int64)

    def check_places(self, places: ArrayLike, n: int) -> NDArray[np.float64]:
        """``places`` as an ``(n, key_dim)`` float64 array of finite keys within
        :data:`PLACE_LIMIT`, else :class:`~habsom.errors.InputError`."""
        a = as_float(places, "places")
        k = self._p.key_dim
        if k == 1 and a.ndim == 1:
            a = a[:, None]
        if a.ndim != 2 or a.shape != (n, k):
            want = f"({n},)" if k == 1 else f"({n}, 3) (x, y, heading)"
            raise InputError(
                f"places must have shape {want} for {self._p.kind} keys, got {a.shape}"
            )
        if not np.isfinite(a).all():
            raise InputError(
                f"places holds NaN or infinite values (first at row "
                f"{int(np.argwhere(~np.isfinite(a))[0][0])})"
            )
        if (np.abs(a) > PLACE_LIMIT).any():
            raise InputError(f"places holds keys beyond +-{PLACE_LIMIT:g}")
        return np.ascontiguousarray(a)

    # ------------------------------------------------------------------ scans
    def step(
        self, winner: int, place: ArrayLike, *, learn: bool = True, forget: bool = True
    ) -> tuple[float, float]:
        """One scan: its ``(novelty, familiar)`` here, read before the update."""
        tr = self.process(
            [winner], np.asarray(place, dtype=np.float64)[None], learn=learn, forget=forget
        )
        return float(tr.novelty[0]), float(tr.familiar[0])

    def read(self, winners: ArrayLike, places: ArrayLike) -> PlaceTrace:
        """The place readouts of a batch; nothing changes."""
        return self.process(winners, places, learn=False)

    def process(
        self, winners: ArrayLike, places: ArrayLike, *, learn: bool = True, forget: bool = True
    ) -> PlaceTrace:
        """A batch in order: each scan read, then (with ``learn``) learned at its place.

        Bit for bit a loop of :meth:`step`. Malformed winners or places are refused
        (:class:`~habsom.errors.InputError`) before anything changes.
        """
        w = self.check_winners(winners)
        keys = self.check_places(places, len(w))
        n = len(w)
        nov, fam = np.ones(n), np.ones(n)
        start = 0
        head = np.empty(0)
        if self._tol is None:
            if not learn:
                return PlaceTrace(nov, fam, self._smooth(nov, keys))
            start = min(self._p.calibration - self.pending, n)
            self._pending.winners.extend(int(v) for v in w[:start])
            self._pending.keys.extend(keys[:start])
            self._pending.forget.extend([bool(forget)] * start)
            head = self._smooth(nov[:start], keys[:start])  # read with the tolerance unset
            if self.pending >= self._p.calibration:
                self._calibrate()
        if start < n:
            self._run(w[start:], keys[start:], learn, forget, nov[start:], fam[start:])
        tail = self._smooth(nov[start:], keys[start:])
        return PlaceTrace(nov, fam, np.concatenate([head, tail]))

    def _smooth(self, nov: NDArray[np.float64], keys: NDArray[np.float64]) -> NDArray[np.float64]:
        """The ``smoothed`` readout of each scan, advancing the ring (module docstring)."""
        n = len(nov)
        out = np.empty(n)
        if not n:
            return out
        restart = np.zeros(n, dtype=bool)
        if self._tol is not None:
            prev = (
                keys[:-1] if self._last is None else np.concatenate([self._last[None], keys[:-1]])
            )
            moved = _moved(prev, keys[len(keys) - len(prev) :])
            restart[n - len(prev) :] = moved > 2.0 * self._tol
        ring, k = self._ring, self._p.smooth
        for t, (v, jump) in enumerate(zip(nov.tolist(), restart.tolist(), strict=True)):
            if jump:
                ring.clear()
            ring.append(v)
            total = 0.0
            for r in ring:
                total += r
            out[t] = total / len(ring)
            if len(ring) >= k:
                del ring[0]
        self._last = np.array(keys[-1], dtype=np.float64)
        return out

    def _calibrate(self) -> None:
        """Set the automatic tolerance from the held scans, then learn them in order."""
        held = self._pending
        keys = np.array(held.keys).reshape(-1, self._p.key_dim)
        self._tol = auto_tolerance(keys)
        self._pending = _Pending()
        w = np.array(held.winners, dtype=np.int64)
        flags = np.array(held.forget)
        for a, b in _runs(flags):
            self._run(w[a:b], keys[a:b], True, bool(flags[a]), np.empty(b - a), np.empty(b - a))

    def _run(
        self,
        w: NDArray[np.int64],
        keys: NDArray[np.float64],
        learn: bool,
        forget: bool,
        nov: NDArray[np.float64],
        fam: NDArray[np.float64],
    ) -> None:
        here, n_here, upd, fresh = self._plan(self._bins(keys), learn)
        run_places(self._y, w, here, n_here, upd, fresh, forget, self._p.habituation(), nov, fam)

    def _bins(self, keys: NDArray[np.float64]) -> NDArray[np.int64]:
        """The place bin of each key (module docstring)."""
        tol = self._tol
        assert tol is not None
        out = np.floor(keys[:, :2] / tol) if keys.shape[1] == 3 else np.floor(keys / tol)
        if keys.shape[1] == 3:
            nh = self._p.heading_bins
            h = np.floor(np.mod(keys[:, 2], _TWO_PI) / (_TWO_PI / nh)) % nh
            out = np.concatenate([out, h[:, None]], axis=1)
        return out.astype(np.int64)

    def _neighbours(self, b: tuple[int, ...]) -> list[tuple[int, ...]]:
        """The places a scan at place ``b`` reads: every place within one bin (wrapping the
        heading), each once."""
        if len(b) == 1:
            return [(b[0] - 1,), b, (b[0] + 1,)]
        nh = self._p.heading_bins
        heads = sorted({(b[2] + d) % nh for d in (-1, 0, 1)})
        return [
            (b[0] + i, b[1] + j, h)
            for i, j in itertools.product((-1, 0, 1), repeat=2)
            for h in heads
        ]

    def _plan(
        self, bins: NDArray[np.int64], learn: bool
    ) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64], NDArray[np.bool_]]:
        """Which slots each scan reads and which it learns at (taking a slot for a new place,
        evicting the least recently learned place when every slot is taken)."""
        n = len(bins)
        width = 3 ** bins.shape[1]
        here = np.full((n, width), -1, dtype=np.int64)
        n_here = np.zeros(n, dtype=np.int64)
        upd = np.full(n, -1, dtype=np.int64)
        fresh = np.zeros(n, dtype=bool)
        slots = self._slots
        prev: tuple[int, ...] | None = None
        found: list[int] = []
        for t, row in enumerate(bins.tolist()):
            b = tuple(row)
            if b != prev:  # the places near the scan before, while no place was taken since
                found = [s for s in map(slots.get, self._neighbours(b)) if s is not None]
                prev = b
            here[t, : len(found)] = found
            n_here[t] = len(found)
            if not learn:
                continue
            s = slots.get(b)
            if s is None:
                s, fresh[t] = self._take_slot(), True
                self._keys[s] = row
                slots[b] = s
                prev = None
            else:
                slots.move_to_end(b)
            self._visit[s] = self._clock
            self._clock += 1
            upd[t] = s
        return here, n_here, upd, fresh

    def _take_slot(self) -> int:
        if len(self._slots) < self.max_places:
            return len(self._slots)
        _, s = self._slots.popitem(last=False)
        self.evicted += 1
        return s

    # ------------------------------------------------------------------ state
    def copy(self) -> PlaceMemory:
        """An independent copy, state included."""
        return PlaceMemory.from_state(self.state_meta(), self.state_arrays())

    def state_arrays(self) -> dict[str, NDArray[Any]]:
        """The state's arrays (the places held, in slot order; the held scans)."""
        used = len(self._slots)
        held = self._pending
        return {
            "efficacy": self._y[:used].copy(),
            "keys": self._keys[:used].copy(),
            "visits": self._visit[:used].copy(),
            "pending_winners": np.array(held.winners, dtype=np.int64),
            "pending_keys": np.array(held.keys, dtype=np.float64).reshape(-1, self._p.key_dim),
            "pending_forget": np.array(held.forget, dtype=np.bool_),
            "ring": np.array(self._ring, dtype=np.float64),
            "last_key": (
                np.zeros((0, self._p.key_dim)) if self._last is None else self._last[None].copy()
            ),
        }

    def state_meta(self) -> dict[str, Any]:
        """The state's JSON-able metadata."""
        return {
            "params": self._p.to_dict(),
            "n_units": self.n_units,
            "tolerance": self._tol,
            "clock": self._clock,
            "evicted": self.evicted,
        }

    @classmethod
    def from_state(cls, meta: dict[str, Any], arrays: dict[str, NDArray[Any]]) -> PlaceMemory:
        """Rebuild a memory from :meth:`state_meta` and :meth:`state_arrays`; a
        :class:`PlaceStateError` naming the problem when they are malformed or inconsistent
        (nothing of the caller's changes)."""
        from habsom.core._place_state import rebuild

        try:
            return rebuild(cls, meta, arrays)
        except PlaceStateError:
            raise
        except (TypeError, ValueError, KeyError) as exc:
            raise PlaceStateError(f"place memory: {exc}") from None

    def __repr__(self) -> str:
        return (
            f"PlaceMemory(n_units={self.n_units}, kind={self._p.kind!r}, "
            f"tolerance={self._tol!r}, places={self.n_places}/{self.max_places})"
        )


def _moved(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """How far each key of ``b`` moved from the row of ``a``: along the route, or in
    ``x, y`` for a pose."""
    d = b[:, :2] - a[:, :2]
    return np.asarray(np.sqrt((d * d).sum(axis=1)), dtype=np.float64)


def _runs(flags: NDArray[np.bool_]) -> Sequence[tuple[int, int]]:
    """``[a, b)`` runs of equal values."""
    edges = [0, *(np.flatnonzero(np.diff(flags.astype(np.int8))) + 1).tolist(), len(flags)]
    return [(a, b) for a, b in itertools.pairwise(edges) if b > a]
