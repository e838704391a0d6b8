"""Every detector behind one small protocol in which a higher score means more novel.

A :class:`Detector` has three methods:

``fit(X)``
    learn the learning phase;
``score(X)``
    score scans with the model frozen (nothing changes);
``stream(X)``
    each scan scored, then learned, in order (how a robot uses a detector), starting from
    the detector's current state.

Batch detectors (scikit-learn, PyOD, the nearest-neighbour ceiling) have no online update;
their ``stream`` refits on a sliding window (:class:`Refit`): the scans of each block of
``max(block, n/10)`` are scored by a model fitted on the last ``window`` scans before it, then
the model is refitted. The first block has nothing to be scored against and scores NaN.

A peer whose Python code runs scan by scan too slowly for the benchmark's time (PySAD's
RobustRandomCutForest, ~10 ms a scan, and xStream, ~0.7 ms) declares a cap, :attr:`DetectorSpec.max_scans`: a run
of ``n`` scans then gives it a thinned stream, every ``k``-th scan with
``k = ceil(n / max_scans)`` (:class:`Thinned`), and each scan it did not see takes the score
of the last scan it saw (only earlier scans, as a robot sampling less often would have).

Settings are each library's defaults, or set from what is known without labels (inputs lie
in ``[0, 1]``; a seed for every random choice). A peer that cannot be imported is reported
by :func:`make_detector` as :class:`~habsom.evaluation.errors.DetectorUnavailableError`
with the reason.
"""

from __future__ import annotations

import importlib
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from habsom.core.protocol import NOVELTY_READOUTS
from habsom.defaults import PRESETS
from habsom.evaluation.errors import DetectorUnavailableError, EvaluationError
from habsom.models.registry import MODELS

__all__ = [
    "DEFAULT_DETECTOR",
    "DETECTORS",
    "Detector",
    "DetectorSpec",
    "Refit",
    "Thinned",
    "make_detector",
    "place_preset_model",
    "stride",
]

Array = NDArray[np.float64]


@runtime_checkable
class Detector(Protocol):
    """What the benchmark needs of a detector (higher score = more novel)."""

    def fit(self, X: Array) -> None:
        """Learn ``X`` (the learning phase), from a fresh state."""
        ...

    def score(self, X: Array) -> Array:
        """Novelty of each row, the model frozen."""
        ...

    def stream(self, X: Array) -> Array:
        """Each row scored, then learned, in order."""
        ...


@dataclass(frozen=True)
class Refit:
    """How a batch detector streams: refit every ``block`` scans on the last ``window``."""

    block: int = 50
    window: int = 2000


class Thinned:
    """A detector that sees every ``k``-th scan; the scans between take the last score.

    ``fit``, ``score`` and ``stream`` pass ``X[::k]`` to ``inner`` (and, to a place-aware
    one, the same rows' place keys); scores are held for the
    ``k - 1`` scans after each scored one, so scan ``i`` gets the score of scan
    ``k * (i // k)``, never of a later scan.
    """

    def __init__(self, inner: Detector, k: int) -> None:
        if k < 1:
            raise EvaluationError(f"thinning stride k={k} must be at least 1")
        self.inner, self.k = inner, k

    def _hold(self, s: Array, n: int) -> Array:
        return np.repeat(np.asarray(s, dtype=np.float64), self.k)[:n]

    def _place(self, place: Array | None) -> dict[str, Array | None]:
        """The keyword ``inner`` takes for the thinned rows' place keys: ``place`` where it
        is place-aware (``uses_place``), none for any other detector."""
        if not getattr(type(self.inner), "uses_place", False):
            return {}
        return {"place": None if place is None else place[:: self.k]}

    def fit(self, X: Array, place: Array | None = None) -> None:
        self.inner.fit(X[:: self.k], **self._place(place))

    def score(self, X: Array, place: Array | None = None) -> Array:
        return self._hold(self.inner.score(X[:: self.k], **self._place(place)), len(X))

    def stream(self, X: Array, place: Array | None = None) -> Array:
        return self._hold(self.inner.stream(X[:: self.k], **self._place(place)), len(X))


def stride(max_scans: int | None, n: int) -> int:
    """The thinning stride of a run of ``n`` scans for a cap of ``max_scans`` (1: every scan).

    >>> stride(None, 5000), stride(150, 150), stride(150, 500), stride(150, 5456)
    (1, 1, 4, 37)
    """
    if max_scans is None or n <= max_scans:
        return 1
    return -(-n // max_scans)


# ------------------------------------------------------------------------------ habsom


def _habsom_model(model: str, dim: int, seed: int, novelty: str | None) -> Any:
    """A habsom model from the registry, its defaults and the readout ``novelty`` (``None``:
    a model without a choice of readout)."""
    from habsom.errors import ModelNotAvailableError
    from habsom.models.registry import make_model

    readout = {} if novelty is None else {"novelty": novelty}
    try:
        return make_model(model, dim, seed=seed, **readout)
    except ModelNotAvailableError as exc:
        raise DetectorUnavailableError(str(exc)) from None


class HabsomDetector:
    """A habsom novelty model (any registry name, any readout), through the model protocol.

    ``fit`` learns one pass with forgetting off (the paper's learning trials of Experiment 1);
    ``score`` is a non-learning pass; ``stream`` learns with forgetting on (the robot in use).
    """

    def __init__(self, model: str, novelty: str | None, seed: int) -> None:
        self.model, self.novelty, self.seed = model, novelty, seed
        self._m: Any = None

    def _fresh(self, dim: int) -> Any:
        if self._m is None or self._m.dim != dim:
            self._m = _habsom_model(self.model, dim, self.seed, self.novelty)
        return self._m

    def fit(self, X: Array) -> None:
        self._m = None
        with warnings.catch_warnings():  # a GWR at capacity says so, and keeps working
            warnings.simplefilter("ignore")
            self._fresh(X.shape[1]).process(X, learn=True, forget=False)

    def score(self, X: Array) -> Array:
        return np.asarray(self._m.score(X), dtype=np.float64)

    def stream(self, X: Array) -> Array:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            out = self._fresh(X.shape[1]).process(X, learn=True, forget=True)
        return np.asarray(out, dtype=np.float64)


# ------------------------------------------------------------------------------ batch


class BatchDetector:
    """Base of detectors that only fit in batches; ``stream`` refits as :class:`Refit` says."""

    refit: ClassVar[Refit] = Refit()

    def __init__(self, seed: int) -> None:
        self.seed = seed

    def fit(self, X: Array) -> None:
        raise NotImplementedError

    def score(self, X: Array) -> Array:
        raise NotImplementedError

    def stream(self, X: Array) -> Array:
        n = len(X)
        block = max(self.refit.block, n // 10)
        out = np.full(n, np.nan)
        for a in range(block, n, block):
            self.fit(X[max(0, a - self.refit.window) : a])
            out[a : a + block] = self.score(X[a : a + block])
        return out


class _Sklearn(BatchDetector):
    """A scikit-learn estimator scored by ``-score_samples`` (its own "higher is normal")."""

    def estimator(self) -> Any:
        """A fresh estimator, the library's defaults (and this detector's seed)."""
        raise NotImplementedError

    def fit(self, X: Array) -> None:
        self._est = self.estimator().fit(X)

    def score(self, X: Array) -> Array:
        return -np.asarray(self._est.score_samples(X), dtype=np.float64)


class IsolationForestDetector(_Sklearn):
    def estimator(self) -> Any:
        from sklearn.ensemble import IsolationForest

        return IsolationForest(random_state=self.seed)


class LocalOutlierFactorDetector(_Sklearn):
    def estimator(self) -> Any:
        from sklearn.neighbors import LocalOutlierFactor

        return LocalOutlierFactor(novelty=True)


class OneClassSVMDetector(_Sklearn):
    def estimator(self) -> Any:
        from sklearn.svm import OneClassSVM

        return OneClassSVM()


class _PyOD(BatchDetector):
    """A PyOD detector scored by ``decision_function`` (higher is more outlying)."""

    cls: ClassVar[str]

    def fit(self, X: Array) -> None:
        module, name = self.cls.rsplit(".", 1)
        self._est = getattr(importlib.import_module(module), name)()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            self._est.fit(X)

    def score(self, X: Array) -> Array:
        return np.asarray(self._est.decision_function(X), dtype=np.float64)


class ECODDetector(_PyOD):
    cls = "pyod.models.ecod.ECOD"


class COPODDetector(_PyOD):
    cls = "pyod.models.copod.COPOD"


class KNNDetector(_PyOD):
    cls = "pyod.models.knn.KNN"


class NearestNeighbourDetector(BatchDetector):
    """Distance to the nearest scan learned so far: the reference ceiling.

    It keeps every scan, so its memory and time grow without bound; ``stream`` is exact
    (every earlier scan, no window).
    """

    def fit(self, X: Array) -> None:
        self._X = np.array(X, dtype=np.float64)

    def score(self, X: Array) -> Array:
        return _nearest(X, self._X)

    def stream(self, X: Array) -> Array:
        out = np.full(len(X), np.nan)
        for a in range(1, len(X), 256):
            b = min(a + 256, len(X))
            out[a:b] = _nearest(X[a:b], X[:a])
            within = _pairwise(X[a:b], X[a:b])
            within[np.triu_indices(b - a)] = np.inf
            out[a:b] = np.minimum(out[a:b], within.min(axis=1))
        return out


def _pairwise(A: Array, B: Array) -> Array:
    from scipy.spatial.distance import cdist

    return np.asarray(cdist(A, B), dtype=np.float64)


def _nearest(A: Array, B: Array) -> Array:
    out = np.empty(len(A))
    for a in range(0, len(A), 256):
        out[a : a + 256] = _pairwise(A[a : a + 256], B).min(axis=1)
    return out


# ------------------------------------------------------------------------------ online


class MiniSomDetector:
    """MiniSom's 10 x 10 map (its defaults), scored by the quantisation error of each scan.

    ``fit`` trains one pass in order (``train(X, len(X))``); ``stream`` scores each scan by its
    distance to the winner, then calls ``update`` with MiniSom's decay over the stream.
    """

    def __init__(self, seed: int) -> None:
        self.seed = seed

    def _fresh(self, dim: int) -> Any:
        from minisom import MiniSom

        return MiniSom(10, 10, dim, random_seed=self.seed)

    def fit(self, X: Array) -> None:
        self._som = self._fresh(X.shape[1])
        self._som.train(X, len(X))

    def score(self, X: Array) -> Array:
        return np.asarray(np.linalg.norm(X - self._som.quantization(X), axis=1), dtype=np.float64)

    def stream(self, X: Array) -> Array:
        som = self._fresh(X.shape[1])
        w = som._weights
        out = np.empty(len(X))
        for t, x in enumerate(X):
            win = som.winner(x)
            out[t] = np.linalg.norm(x - w[win])
            som.update(x, win, t, len(X))
        return out


class HalfSpaceTreesDetector:
    """River's ``HalfSpaceTrees`` (its defaults; inputs already in ``[0, 1]``)."""

    def __init__(self, seed: int) -> None:
        self.seed = seed

    def _fresh(self) -> Any:
        from river.anomaly import HalfSpaceTrees

        return HalfSpaceTrees(seed=self.seed)

    def fit(self, X: Array) -> None:
        self._m = self._fresh()
        for x in _dicts(X):
            self._m.learn_one(x)

    def score(self, X: Array) -> Array:
        return np.array([self._m.score_one(x) for x in _dicts(X)])

    def stream(self, X: Array) -> Array:
        m = self._fresh()
        out = np.empty(len(X))
        for i, x in enumerate(_dicts(X)):
            out[i] = m.score_one(x)
            m.learn_one(x)
        return out


def _dicts(X: Array) -> list[dict[int, float]]:
    return [dict(enumerate(row)) for row in X.tolist()]


class PySADDetector:
    """A PySAD streaming model: ``score_partial`` then ``fit_partial`` for each scan."""

    def __init__(self, cls: str, seed: int, **kwargs: Any) -> None:
        self.cls, self.seed, self.kwargs = cls, seed, kwargs

    def _fresh(self, dim: int) -> Any:
        models = importlib.import_module("pysad.models")
        kw = dict(self.kwargs)
        if self.cls == "RSHash":  # needs the inputs' bounds: [0, 1] by construction
            kw.update(feature_mins=np.zeros(dim), feature_maxes=np.ones(dim))
        return getattr(models, self.cls)(random_state=self.seed, **kw)

    def fit(self, X: Array) -> None:
        self._m = self._fresh(X.shape[1])
        for x in X:
            self._m.fit_partial(x)

    def score(self, X: Array) -> Array:
        return np.array([float(self._m.score_partial(x)) for x in X])

    def stream(self, X: Array) -> Array:
        m = self._fresh(X.shape[1])
        out = np.empty(len(X))
        for i, x in enumerate(X):
            out[i] = float(m.score_partial(x))
            m.fit_partial(x)
        return out


# ------------------------------------------------------------------------------ registry


@dataclass(frozen=True)
class DetectorSpec:
    """A detector of the benchmark: its name, family, the module it needs, and a factory.

    Attributes
    ----------
    name : str
        Row name in the report (``"som-efficacy"``, ``"IsolationForest"``, ...).
    family : str
        ``"habsom"``, ``"scikit-learn"``, ``"River"``, ``"PySAD"``, ``"PyOD"``, ``"MiniSom"``
        or ``"reference"``.
    requires : str
        Module that must import (a missing one skips the detector with the reason).
    online : bool
        Whether ``stream`` learns scan by scan (else it refits windows, :class:`Refit`).
    build : callable
        ``build(seed) -> Detector``.
    max_scans, max_scans_quick : int, optional
        The most scans one run (learning and test phase together) gives it, in a full and
        in a ``--quick`` benchmark; more are thinned (:func:`stride`, :class:`Thinned`).
        ``None``: every scan.
    """

    name: str
    family: str
    requires: str
    online: bool
    build: Callable[[int], Detector]
    max_scans: int | None = None
    max_scans_quick: int | None = None

    def cap(self, quick: bool) -> int | None:
        """:attr:`max_scans_quick` in a quick benchmark, else :attr:`max_scans`."""
        return self.max_scans_quick if quick else self.max_scans


def _habsom(model: str, novelty: str | None) -> DetectorSpec:
    return DetectorSpec(
        model if novelty is None else f"{model}-{novelty}",
        "habsom",
        "habsom",
        True,
        lambda s: HabsomDetector(model, novelty, s),
    )


def _readouts(model: str) -> tuple[str | None, ...]:
    """The readouts the benchmark runs ``model`` with: those its parameter table offers
    (``None``: a model without a ``novelty`` parameter; every readout for a model whose
    module is missing, which the benchmark then reports as unavailable)."""
    from habsom.core.params import Options, by_name
    from habsom.errors import ModelNotAvailableError
    from habsom.models.registry import model_class

    try:
        table = by_name(model_class(model).PARAMS)
    except ModelNotAvailableError:
        return NOVELTY_READOUTS
    if "novelty" not in table:
        return (None,)
    return tuple(v for c in table["novelty"].accepted if isinstance(c, Options) for v in c.values)


def _pysad(
    name: str, max_scans: tuple[int | None, int | None] | None = None, **kwargs: Any
) -> DetectorSpec:
    return DetectorSpec(
        name,
        "PySAD",
        "pysad.models",
        True,
        lambda s: PySADDetector(name, s, **kwargs),
        *(max_scans or (None, None)),
    )


# ------------------------------------------------------------------------------ place


def place_preset_model(dim: int, seed: int) -> Any:
    """A fresh model of the place-aware default
    (:data:`~habsom.core.place_novelty.PLACE_PRESET`), for scans of ``dim`` inputs."""
    from habsom.core.place_novelty import PLACE_PRESET
    from habsom.models.registry import make_model

    params = {k: v for k, v in PLACE_PRESET.items() if k != "model"}
    return make_model(str(PLACE_PRESET["model"]), dim, seed=seed, **params)


class HabsomPlaceDetector(HabsomDetector):
    """A habsom model with a place memory (:class:`~habsom.core.place_novelty.PlaceNovelty`):
    the scan readout combined with the novelty at this place.

    ``place``: metres along the run of each scan, as odometry reports it. With it, the model
    is :data:`~habsom.core.place_novelty.PLACE_PRESET`'s; without it (``None``: no odometry)
    the detector is the plain ``model``-``novelty`` :class:`HabsomDetector`, its scan readout
    alone. ``fit`` learns the model
    with forgetting off, then the place memory the learned model's winners; ``score`` reads
    both frozen; ``stream`` scores then learns each scan, both with forgetting on.
    """

    uses_place: ClassVar[bool] = True

    def __init__(self, model: str, novelty: str | None, combine: str, seed: int) -> None:
        super().__init__(model, novelty, seed)
        self.combine = combine
        self._pn: Any = None

    def _paired(self, dim: int) -> Any:
        from habsom.core.place_novelty import PlaceNovelty

        self._pn = PlaceNovelty(place_preset_model(dim, self.seed), combine=self.combine)
        return self._pn

    def fit(self, X: Array, place: Array | None = None) -> None:
        if place is None:
            self._pn = None
            super().fit(X)
            return
        self._m = None
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            self._paired(X.shape[1]).fit(X, place)

    def score(self, X: Array, place: Array | None = None) -> Array:
        if place is None or self._pn is None:
            return super().score(X)
        return np.asarray(self._pn.score(X, place), dtype=np.float64)

    def stream(self, X: Array, place: Array | None = None) -> Array:
        if place is None:
            return super().stream(X)
        self._m = None
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            out = self._paired(X.shape[1]).process(X, place, learn=True, forget=True)
        return np.asarray(out, dtype=np.float64)


def _place_specs() -> tuple[DetectorSpec, ...]:
    """The place-aware habsom detectors: the place-aware default (combined; the place
    readout alone), falling back to the detection default without places."""
    model, novelty = str(PRESETS["detect"]["model"]), str(PRESETS["detect"]["novelty"])
    return (
        DetectorSpec(
            f"{model}-{novelty}-place",
            "habsom",
            "habsom",
            True,
            lambda s: HabsomPlaceDetector(model, novelty, "noisy-or", s),
        ),
        DetectorSpec(
            f"{model}-place",
            "habsom",
            "habsom",
            True,
            lambda s: HabsomPlaceDetector(model, novelty, "place", s),
        ),
    )


#: The most scans one run gives RobustRandomCutForest (full benchmark; ``--quick``).
RRCF_MAX_SCANS, RRCF_MAX_SCANS_QUICK = 150, 40
#: The most scans one run gives xStream (full benchmark; ``--quick``).
XSTREAM_MAX_SCANS, XSTREAM_MAX_SCANS_QUICK = 2000, 600

#: Every detector, in the report's order: each registered habsom model (the registry's
#: order, plugins included) with each readout, then the peers.
DETECTORS: dict[str, DetectorSpec] = {
    d.name: d
    for d in (
        *(_habsom(model, novelty) for model in MODELS for novelty in _readouts(model)),
        DetectorSpec(
            "IsolationForest", "scikit-learn", "sklearn.ensemble", False, IsolationForestDetector
        ),
        DetectorSpec(
            "LocalOutlierFactor",
            "scikit-learn",
            "sklearn.neighbors",
            False,
            LocalOutlierFactorDetector,
        ),
        DetectorSpec("OneClassSVM", "scikit-learn", "sklearn.svm", False, OneClassSVMDetector),
        DetectorSpec("HalfSpaceTrees", "River", "river.anomaly", True, HalfSpaceTreesDetector),
        # ~0.7 ms a scan learned or scored: every scan of UCI would cost it ~12 CPU s a seed.
        _pysad("xStream", max_scans=(XSTREAM_MAX_SCANS, XSTREAM_MAX_SCANS_QUICK)),
        _pysad("LODA"),
        _pysad("RSHash"),
        # 100 trees of 256 scans each, ~4-13 ms a scan learned and ~7-10 ms a scan scored:
        # every scan of UCI would cost it ~90 CPU s a run.
        _pysad("RobustRandomCutForest", max_scans=(RRCF_MAX_SCANS, RRCF_MAX_SCANS_QUICK)),
        DetectorSpec("ECOD", "PyOD", "pyod.models.ecod", False, ECODDetector),
        DetectorSpec("COPOD", "PyOD", "pyod.models.copod", False, COPODDetector),
        DetectorSpec("KNN", "PyOD", "pyod.models.knn", False, KNNDetector),
        DetectorSpec("MiniSom", "MiniSom", "minisom", True, MiniSomDetector),
        DetectorSpec(
            "nearest-neighbour", "reference", "scipy.spatial", False, NearestNeighbourDetector
        ),
        *_place_specs(),
    )
}


#: habsom's default configuration for detection in the benchmark: the one detector a user gets
#: without choosing among the readouts, the command line's ``--preset detect``. The report
#: shows its row on every scenario and protocol, beside habsom's best readout there.
DEFAULT_DETECTOR = "{model}-{novelty}".format(**PRESETS["detect"])


def make_detector(name: str, seed: int, dim: int = 16) -> Detector:
    """Build detector ``name`` for ``seed``.

    Raises
    ------
    EvaluationError
        Unknown name.
    DetectorUnavailableError
        Its library does not import here, or the habsom model or readout does not exist; the
        message says why.
    """
    try:
        spec = DETECTORS[name]
    except KeyError:
        raise EvaluationError(f"unknown detector {name!r}; known: {', '.join(DETECTORS)}") from None
    try:
        importlib.import_module(spec.requires)
    except ImportError as exc:
        raise DetectorUnavailableError(
            f"{spec.family} is not installed ({exc.name or spec.requires} missing): "
            "pip install 'habsom[benchmark]'"
        ) from None
    det = spec.build(seed)
    if isinstance(det, HabsomDetector):
        det._fresh(dim)  # an unknown model or readout is reported now, not mid-run
    return det


# ------------------------------------------------------------------------------ delayed learning


class DelayedHabsomDetector(HabsomDetector):
    """A habsom model whose stream learns each scan later
    (:class:`~habsom.pipeline.delayed.DelayedLearning`, ``form`` and ``delay``).

    ``fit`` and ``score`` are :class:`HabsomDetector`'s: the delay is an option of a stream
    and does not apply to learn-then-score, whose figures are those of the plain model.
    ``stream`` learns with forgetting on, each scan up to ``delay`` presentations after
    scoring it; the scans still waiting at the end are not learned (nothing is scored after).
    """

    def __init__(self, model: str, novelty: str | None, seed: int, form: str, delay: int) -> None:
        super().__init__(model, novelty, seed)
        self.form, self.delay = form, delay

    def stream(self, X: Array) -> Array:
        from habsom.pipeline.delayed import DelayedLearning

        delayed = DelayedLearning(self._fresh(X.shape[1]), self.delay, form=self.form)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            out = delayed.process(X, learn=True, forget=True)
        return np.asarray(out, dtype=np.float64)


def delayed_detector(model: str, novelty: str | None, form: str, delay: int) -> DetectorSpec:
    """The benchmark's entry of habsom model ``model`` read by ``novelty``, streaming with
    delayed learning: named ``{model}-{novelty}-{form}{delay}`` (``gwr-range-defer5``)."""
    base = model if novelty is None else f"{model}-{novelty}"
    return DetectorSpec(
        f"{base}-{form}{delay}",
        "habsom",
        "habsom",
        True,
        lambda s: DelayedHabsomDetector(model, novelty, s, form, delay),
    )


#: The delayed-learning entries of the benchmark (docs/streaming.md): habsom's detection
#: preset streaming with the default form of delay (the hold, at most 5 presentations) and
#: with the deferral of 5.
DETECTORS.update(
    {d.name: d for d in (delayed_detector("gwr", "range", f, 5) for f in ("hold", "defer"))}
)


# ------------------------------------------------------------------------------ place


@runtime_checkable
class PlaceDetector(Protocol):
    """A detector that takes each scan's place key (:meth:`Scenario.places
    <habsom.evaluation.scenarios.Scenario.places>`): its class sets ``uses_place = True``,
    and the benchmark's runner calls its methods with ``place=`` (an ``(n,)`` array of
    keys, or ``None`` where the scenario has no odometry)."""

    uses_place: ClassVar[bool]

    def fit(self, X: Array, place: Array | None = None) -> None:
        """Learn ``X`` (the learning phase), taken at ``place``, from a fresh state."""
        ...

    def score(self, X: Array, place: Array | None = None) -> Array:
        """Novelty of each row, taken at ``place``, the model frozen."""
        ...

    def stream(self, X: Array, place: Array | None = None) -> Array:
        """Each row scored, then learned, in order."""
        ...


#: The place-restricted ceiling's tolerance (m): learning scans this near the same place.
PLACE_TOLERANCE_M = 0.5


def _check_places(place: Array | None, n: int) -> Array | None:
    if place is None:
        return None
    p = np.asarray(place, dtype=np.float64)
    if p.shape != (n,) or not np.isfinite(p).all():
        raise EvaluationError(f"place keys {p.shape} must be {n} finite numbers, one a scan")
    return p


class NearestNeighbourPlaceDetector(NearestNeighbourDetector):
    """Distance to the nearest learned scan taken near the same place: the place ceiling.

    A scan's reference set is the learning scans whose place key lies within
    ``tolerance_m`` of its own (in ``stream``, the earlier scans within it). A scan with
    no learned scan that near, and every scan where there are no place keys (``place`` is
    ``None``: no odometry), gets the plain ceiling's distance, to the nearest learned scan
    anywhere (:class:`NearestNeighbourDetector`). Like it, it keeps every scan.
    """

    uses_place: ClassVar[bool] = True

    def __init__(self, seed: int, tolerance_m: float = PLACE_TOLERANCE_M) -> None:
        super().__init__(seed)
        if not (np.isfinite(tolerance_m) and tolerance_m >= 0):
            raise EvaluationError(f"tolerance_m={tolerance_m!r} must be a finite number >= 0")
        self.tolerance_m = float(tolerance_m)
        self._P: Array | None = None

    def fit(self, X: Array, place: Array | None = None) -> None:
        super().fit(X)
        self._P = _check_places(place, len(X))

    def score(self, X: Array, place: Array | None = None) -> Array:
        p = _check_places(place, len(X))
        if p is None or self._P is None:
            return super().score(X)
        out = np.empty(len(X))
        for a in range(0, len(X), 256):
            b = min(a + 256, len(X))
            out[a:b] = self._restricted(X[a:b], p[a:b], self._X, self._P)
        return out

    def stream(self, X: Array, place: Array | None = None) -> Array:
        p = _check_places(place, len(X))
        if p is None:
            return super().stream(X)
        out = np.full(len(X), np.nan)
        for a in range(1, len(X), 256):
            b = min(a + 256, len(X))
            earlier = np.arange(b)[None, :] < np.arange(a, b)[:, None]
            out[a:b] = self._restricted(X[a:b], p[a:b], X[:b], p[:b], earlier)
        return out

    def _restricted(
        self, A: Array, pa: Array, B: Array, pb: Array, allowed: NDArray[np.bool_] | None = None
    ) -> Array:
        """Each row of ``A``'s distance to the nearest allowed row of ``B`` within the
        tolerance of its place, else to the nearest allowed row anywhere."""
        d = _pairwise(A, B)
        if allowed is not None:
            d = np.where(allowed, d, np.inf)
        near = np.abs(pa[:, None] - pb[None, :]) <= self.tolerance_m
        here = np.where(near, d, np.inf).min(axis=1)
        return np.asarray(np.where(np.isfinite(here), here, d.min(axis=1)), dtype=np.float64)


DETECTORS["nearest-neighbour-place"] = DetectorSpec(
    "nearest-neighbour-place", "reference", "scipy.spatial", False, NearestNeighbourPlaceDetector
)
__all__ += ["PLACE_TOLERANCE_M", "NearestNeighbourPlaceDetector", "PlaceDetector"]
