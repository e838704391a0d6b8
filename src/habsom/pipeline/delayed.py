"""Delayed learning: a model that scores each scan before the scans around it are learned.

A model that learns every scan right after scoring it learns a new object within a few
presentations: the first scans of the object are novel, the next ones much less, because the
model has just learned their neighbours. :class:`DelayedLearning` wraps any model of the
protocol (:class:`~habsom.core.protocol.NoveltyModel`) and keeps the scans it has scored in a
queue, learning each of them later, in order. Three forms, each bounded by ``delay``:

``"rolling"``
    scan ``x_t`` is learned right after ``x_{t+delay}`` has been scored: at presentation
    ``t`` the model scores ``x_t`` having learned up to ``x_{t-delay-1}``, then learns
    ``x_{t-delay}``. Every scan waits exactly ``delay`` presentations.
``"block"``
    the scans are scored in blocks of ``delay + 1`` with the model frozen, and each block is
    learned once its last scan has been scored: a scan waits between 0 and ``delay``
    presentations. The fast form: a block is scored and learned by one batch call each.
``"hold"``
    a scan is learned at once unless its novelty is above the alarm level, the
    :data:`ALARM_QUANTILE` of the novelty of the last :data:`ALARM_WINDOW` scans presented
    for learning (no labels); a scan above it is held, with the scans after it, until a scan
    falls below it again or the first held scan has waited ``delay`` presentations; then the
    held scans are learned, in order.
``"defer"``
    a scan above the alarm level waits exactly ``delay`` presentations, as in the rolling
    form; a scan below it is learned at once, before the novel scans still waiting (the
    model learns the scans out of order).

``delay=0`` is the model itself, bit for bit, in every form. The wrapper is itself a model
of the protocol: ``process`` gives the numbers of a ``step`` loop, ``score`` and every call
with ``learn=False`` change nothing (a scan presented with ``learn=False`` is scored and
never queued, nor does it move the queue on), bad input is refused with the state unchanged,
and the queued scans (and the hold's recent novelties) are part of its state file
(:meth:`DelayedLearning.save`, :meth:`DelayedLearning.load`). Delays count presentations;
where the presenter presents one scan per ``m`` metres of odometry, a delay of ``d``
presentations is ``d * m`` metres.

Examples
--------
>>> import numpy as np
>>> from habsom.models.registry import make_model
>>> X = np.random.default_rng(0).random((6, 4))
>>> d = DelayedLearning(make_model("som", 4, seed=0, rows=3, cols=3), delay=2, form="rolling")
>>> _ = d.process(X)
>>> d.n_learned, d.n_pending
(4, 2)
"""

from __future__ import annotations

import os
from collections import deque
from typing import Any, ClassVar, Literal, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from habsom.core.batch import BatchModel
from habsom.core.inputs import INPUT_LIMIT, as_array
from habsom.core.protocol import NoveltyModel, Trace
from habsom.errors import ParameterError, StateFileError

__all__ = [
    "ALARM_QUANTILE",
    "ALARM_WINDOW",
    "DEFAULT_DELAY",
    "DEFAULT_FORM",
    "FORMS",
    "DelayForm",
    "DelayedLearning",
    "load_model",
    "with_delay",
]

#: The forms of delay (see the module's text).
DelayForm = Literal["rolling", "block", "hold", "defer"]
FORMS: tuple[DelayForm, ...] = ("rolling", "block", "hold", "defer")
#: The default, chosen from the streaming studies (docs/streaming.md): learning stops while
#: the scans are above the alarm level, for at most 5 presentations; the form that stayed
#: closest to the plain stream on every scenario, for the range readout and the mismatch
#: readouts alike, and found an event more for the detection preset.
DEFAULT_FORM: DelayForm = "hold"
DEFAULT_DELAY = 5
#: The alarm level of the hold and the deferral: this quantile of the recent novelties...
ALARM_QUANTILE = 0.9
#: ... of the last this many scans presented for learning.
ALARM_WINDOW = 500
#: Prefix of the wrapped model's arrays in the wrapper's state file.
_INNER = "model_"


def _checked_delay(delay: Any) -> int:
    if isinstance(delay, bool) or not isinstance(delay, int | np.integer) or delay < 0:
        raise ParameterError(f"delay={delay!r} must be a whole number of presentations, >= 0")
    return int(delay)


def _checked_form(form: Any) -> DelayForm:
    if form not in FORMS:
        raise ParameterError(f"form={form!r} must be one of {', '.join(FORMS)}")
    return cast(DelayForm, form)


class DelayedLearning(BatchModel):
    """Any model, learning each scan up to ``delay`` presentations after scoring it.

    Parameters
    ----------
    model : NoveltyModel
        The model to wrap (any registered model); the wrapper owns it from now on.
    delay : int, default=DEFAULT_DELAY
        The most presentations a scan waits between being scored and being learned
        (``0``: learned right after it is scored, as the model alone does).
    form : {"rolling", "block", "hold", "defer"}, default=DEFAULT_FORM
        How the scans wait (see the module's text).

    Attributes
    ----------
    model : NoveltyModel
        The wrapped model: it has learned every scan but the queued ones.
    """

    name: ClassVar[str] = "delayed"

    def __init__(
        self, model: NoveltyModel, delay: int = DEFAULT_DELAY, *, form: str = DEFAULT_FORM
    ) -> None:
        self.model = model
        self.delay = _checked_delay(delay)
        self.form = _checked_form(form)
        # Each queued scan: its inputs, its forget flag, the presentation it was scored at.
        self._queue: deque[tuple[NDArray[np.float64], bool, int]] = deque()
        self._recent: deque[float] = deque(maxlen=ALARM_WINDOW)
        self._presented = 0  # scans presented for learning so far
        self._last: int | None = None
        #: The winner's distance and efficacy of the last scan :meth:`step` scored, where
        #: the wrapped model tells them (``None`` otherwise).
        self.last_distance: float | None = None
        self.last_efficacy: float | None = None

    def __getattr__(self, name: str) -> Any:
        """What the wrapped model shows of itself (its parameters, efficacies, picture),
        where it has it: the readers of a run's model see the model that learns."""
        if name in _SHOWN and "model" in self.__dict__:
            return getattr(self.__dict__["model"], name)
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    # ------------------------------------------------------------------ the protocol
    @property
    def dim(self) -> int:
        """Inputs per scan (the wrapped model's)."""
        return self.model.dim

    @property
    def n_units(self) -> int:
        """Unit ids the wrapped model's winners take (a place memory sizes itself by it)."""
        from habsom.core.place import unit_count

        return unit_count(self.model)

    @property
    def n_learned(self) -> int:
        """Scans learned so far; the queued ones are not yet."""
        return self.model.n_learned

    @property
    def n_pending(self) -> int:
        """Scans scored but not yet learned."""
        return len(self._queue)

    @property
    def last_winner(self) -> int | None:
        """The winner of the last scan scored (not of the last scan learned)."""
        return self.model.last_winner if self.delay == 0 else self._last

    def check_batch(self, X: ArrayLike) -> NDArray[np.float64]:
        """``X`` as a valid float64 batch of shape ``(n, dim)``, else an ``InputError``."""
        return self.model.check_batch(X)

    def score(self, X: ArrayLike) -> NDArray[np.float64]:
        """Novelty of each row without any update (the queue is not learned either)."""
        return self.model.score(X)

    def step(self, x: ArrayLike, *, learn: bool = True, forget: bool = True) -> float:
        """Score one scan with the model as it is; queue it to be learned (``learn``).

        ``forget`` is kept with the scan and applies when it is learned. Raises
        :class:`~habsom.errors.InputError` for a malformed scan, the state unchanged.
        """
        if self.delay == 0:
            out = self.model.step(x, learn=learn, forget=forget)
        else:  # refuses a bad scan before anything changes
            out = self.model.step(x, learn=False)
            self._last = self.model.last_winner
        self.last_distance = getattr(self.model, "last_distance", None)
        self.last_efficacy = getattr(self.model, "last_efficacy", None)
        if learn and self.delay:
            self._queued(as_array(x, "scan", ndim=1).copy(), bool(forget), out)
        return out

    def _batch(self, X: ArrayLike, *, learn: bool, forget: bool, measure: bool) -> Trace:
        if self.delay == 0:
            if measure:
                return self.model.trace(X, learn=learn, forget=forget)
            nov, win = self.model.process(X, learn=learn, forget=forget, return_winners=True)
            return _untraced(nov, win)
        A = self.check_batch(X)
        if not learn or not len(A):
            t = self._frozen(A, measure)
        elif self.form == "block":
            t = _joined([self._block_part(part, forget, measure) for part in self._parts(A)])
        else:
            t = self._each(A, forget, measure)
        if len(A):
            self._last = int(t.winners[-1])
        return t

    # ------------------------------------------------------------------ the queue
    def _frozen(self, A: NDArray[np.float64], measure: bool) -> Trace:
        """Rows scored by the model as it is, nothing learned."""
        if measure:
            return self.model.trace(A, learn=False)
        nov, win = self.model.process(A, learn=False, return_winners=True)
        return _untraced(nov, win)

    def _parts(self, A: NDArray[np.float64]) -> list[NDArray[np.float64]]:
        """``A`` cut where the queue of blocks fills."""
        first = self.delay + 1 - len(self._queue)
        cuts = range(first, len(A), self.delay + 1)
        return np.split(A, list(cuts))

    def _block_part(self, part: NDArray[np.float64], forget: bool, measure: bool) -> Trace:
        trace = self._frozen(part, measure)
        t = self._presented
        self._queue.extend((row.copy(), forget, t + i) for i, row in enumerate(part))
        self._presented += len(part)
        if len(self._queue) > self.delay:
            self.flush()
        return trace

    def _each(self, A: NDArray[np.float64], forget: bool, measure: bool) -> Trace:
        """Each row scored by the model as it is, then queued (as :meth:`step` does)."""
        if measure:
            parts = []
            for i in range(len(A)):
                parts.append(self._frozen(A[i : i + 1], measure=True))
                self._queued(A[i].copy(), forget, float(parts[-1].novelty[0]))
            return _joined(parts)
        nov, win = np.empty(len(A)), np.empty(len(A), dtype=np.int64)
        m = self.model
        for i, x in enumerate(A):
            nov[i] = s = m.step(x, learn=False)
            win[i] = cast(int, m.last_winner)
            self._queued(x.copy(), forget, s)
        return _untraced(nov, win)

    def _queued(self, x: NDArray[np.float64], forget: bool, novelty: float) -> None:
        """Queue a scored scan; learn what has waited long enough."""
        t = self._presented
        self._presented += 1
        if self.form in ("rolling", "block"):
            self._queue.append((x, forget, t))
            if len(self._queue) > self.delay:
                if self.form == "block":
                    self.flush()
                else:
                    x0, f0, _ = self._queue.popleft()
                    self.model.step(x0, learn=True, forget=f0)
            return
        recent = self._recent
        level = float(np.quantile(np.fromiter(recent, float), ALARM_QUANTILE)) if recent else np.inf
        recent.append(novelty)
        if self.form == "hold":
            self._queue.append((x, forget, t))
            if not (novelty > level and len(self._queue) <= self.delay):
                self.flush()
            return
        while self._queue and self._queue[0][2] <= t - self.delay:
            x0, f0, _ = self._queue.popleft()
            self.model.step(x0, learn=True, forget=f0)
        if novelty > level:
            self._queue.append((x, forget, t))
        else:
            self.model.step(x, learn=True, forget=forget)

    def flush(self) -> None:
        """Learn every queued scan now, in order (at the end of a run, say)."""
        while self._queue:
            forget = self._queue[0][1]
            run = []
            while self._queue and self._queue[0][1] == forget:
                run.append(self._queue.popleft()[0])
            self.model.process(np.stack(run), learn=True, forget=forget)

    def copy(self) -> DelayedLearning:
        """An independent copy, the queue included."""
        out = DelayedLearning(self.model.copy(), self.delay, form=self.form)
        out._queue.extend((x.copy(), f, t) for x, f, t in self._queue)
        out._recent.extend(self._recent)
        out._presented = self._presented
        out._last = self._last
        return out

    # ------------------------------------------------------------------ state files
    def state_arrays(self) -> dict[str, NDArray[Any]]:
        """The wrapped model's arrays (each name prefixed ``model_``), the queued scans
        ``pending`` ``(n_pending, dim)``, their ``pending_forget`` flags and the presentations
        they were scored at, ``pending_at``, and the ``recent`` novelties the alarm level is
        taken from (oldest first)."""
        out = {_INNER + k: v for k, v in self.model.state_arrays().items()}
        rows = [x for x, _, _ in self._queue]
        out["pending"] = np.stack(rows) if rows else np.empty((0, self.dim))
        out["pending_forget"] = np.array([f for _, f, _ in self._queue], dtype=np.bool_)
        out["pending_at"] = np.array([t for _, _, t in self._queue], dtype=np.int64)
        out["recent"] = np.array(self._recent, dtype=np.float64)
        return out

    def state_meta(self) -> dict[str, Any]:
        """The delay, the form, the scans presented for learning, and the wrapped model's name
        and metadata."""
        return {
            "delay": self.delay,
            "form": self.form,
            "presented": self._presented,
            "inner_model": self.model.name,
            "inner": self.model.state_meta(),
        }

    @classmethod
    def from_state(cls, meta: dict[str, Any], arrays: dict[str, NDArray[Any]]) -> DelayedLearning:
        """Rebuild the wrapper from :meth:`state_meta` and :meth:`state_arrays`.

        Raises
        ------
        ValueError
            Naming the first inconsistency (the wrapped model's, or of the queue).
        """
        from habsom.models.registry import model_class

        name = meta.get("inner_model")
        if not isinstance(name, str) or not isinstance(meta.get("inner"), dict):
            raise ValueError("a delayed model's state names no wrapped model")
        try:
            delay, form = _checked_delay(meta.get("delay")), _checked_form(meta.get("form"))
        except ParameterError as exc:
            raise ValueError(str(exc)) from None
        inner = {k[len(_INNER) :]: v for k, v in arrays.items() if k.startswith(_INNER)}
        extra = set(arrays) - {_INNER + k for k in inner} - set(_QUEUE)
        if extra:
            raise ValueError(f"unexpected arrays {sorted(extra)} in a delayed model's state")
        model = model_class(name).from_state(meta["inner"], inner)
        out = cls(model, delay, form=form)
        presented = meta.get("presented")
        if isinstance(presented, bool) or not isinstance(presented, int) or presented < 0:
            raise ValueError(f"presented={presented!r} must be a count of scans, >= 0")
        rows, flags, at, recent = _checked_queue(arrays, delay, model.dim, presented)
        out._queue.extend(
            (x.copy(), bool(f), int(t)) for x, f, t in zip(rows, flags, at, strict=True)
        )
        out._recent.extend(recent.tolist())
        out._presented = presented
        return out

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the whole state, queue included, to one file atomically
        (:mod:`habsom.state`)."""
        from habsom.state import save_state

        save_state(path, cast(NoveltyModel, self))  # it reads the name and the state only

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> DelayedLearning:
        """Read a wrapper written by :meth:`save`; :class:`~habsom.errors.StateFileError`
        for any defect, or for a file that holds a model without delay."""
        from habsom.state import read_state

        name, meta, arrays = read_state(path)
        if name != cls.name:
            raise StateFileError(
                f"{path}: holds a {name!r} model without delayed learning; read it with "
                "habsom.state.load_state"
            )
        try:
            return cls.from_state(meta, arrays)
        except (TypeError, ValueError) as exc:
            raise StateFileError(f"{path}: {exc}") from None

    def __repr__(self) -> str:
        return (
            f"DelayedLearning({self.model!r}, delay={self.delay}, form={self.form!r}), "
            f"{self.n_pending} pending"
        )


#: The wrapped model's attributes the wrapper shows as its own (:meth:`__getattr__`).
_SHOWN = frozenset(["params", "efficacy", "map_layout", "draw_map", "view_header", "view_frame"])


def with_delay(model: NoveltyModel, delay: int | None, delay_form: str | None) -> NoveltyModel:
    """``model`` learning with ``delay`` and ``delay_form``; ``None``: not given.

    A model without delay is wrapped in :class:`DelayedLearning` where ``delay`` is above 0
    (its form ``delay_form``, else :data:`DEFAULT_FORM`) and returned as it is for ``0`` or
    ``None``, so that no delay is the model itself, bit for bit. A model that already learns
    with a delay (one loaded from its state file) keeps its own: a ``delay`` or
    ``delay_form`` given must be the same.

    Raises
    ------
    ParameterError
        A bad delay or form; a form without a delay; a delay or form other than the loaded
        model's.
    """
    delay = None if delay is None else _checked_delay(delay)
    form = None if delay_form is None else _checked_form(delay_form)
    if isinstance(model, DelayedLearning):
        if (delay is not None and delay != model.delay) or form not in (None, model.form):
            given = [f"delay={delay}"] if delay is not None else []
            given += [f"delay_form={form}"] if form is not None else []
            raise ParameterError(
                f"{', '.join(given)}: the saved model learns with a delay of {model.delay} "
                f"presentations, form {model.form} (its queued scans wait for them); give "
                "these, or neither"
            )
        return cast(NoveltyModel, model)
    if not delay:
        if form is not None:
            raise ParameterError(f"delay_form={form}: a form of delay; give a delay above 0 too")
        return model
    return cast(NoveltyModel, DelayedLearning(model, delay, form=form or DEFAULT_FORM))


def load_model(path: str | os.PathLike[str]) -> NoveltyModel:
    """The model of a state file, with delayed learning where it was saved with it
    (:meth:`DelayedLearning.load`), else as :func:`habsom.state.load_state` reads it;
    :class:`~habsom.errors.StateFileError` for any defect."""
    from habsom.state import load_state, read_state

    if read_state(path)[0] == DelayedLearning.name:
        return cast(NoveltyModel, DelayedLearning.load(path))
    return load_state(path)


def _untraced(nov: NDArray[np.float64], win: NDArray[np.int64]) -> Trace:
    """A trace of novelties and winners whose distances and efficacies were not measured."""
    nan = np.full(len(nov), np.nan)
    return Trace(novelty=nov, winners=win, distance=nan, efficacy=nan)


#: The wrapper's own arrays in its state file, beside the wrapped model's.
_QUEUE = ("pending", "pending_forget", "pending_at", "recent")


def _checked_queue(
    arrays: dict[str, NDArray[Any]], delay: int, dim: int, presented: int
) -> tuple[NDArray[np.float64], NDArray[np.bool_], NDArray[np.int64], NDArray[np.float64]]:
    """The queued scans, their flags and presentations, and the recent novelties, checked
    against the delay, the model and the count of scans presented."""
    if missing := [k for k in _QUEUE if k not in arrays]:
        raise ValueError(f"a delayed model's state lacks the arrays {missing}")
    rows, flags, at, recent = (arrays[k] for k in _QUEUE)
    k = len(rows)
    if rows.dtype != np.float64 or rows.ndim != 2 or rows.shape[1] != dim:
        raise ValueError(
            f"pending has {rows.dtype} shape {rows.shape}, expected (n, {dim}) float64"
        )
    for name, a, dtype in (("pending_forget", flags, np.bool_), ("pending_at", at, np.int64)):
        if a.dtype != dtype or a.shape != (k,):
            raise ValueError(
                f"{name} has {a.dtype} shape {a.shape}, expected ({k},) {np.dtype(dtype)}"
            )
    if k > delay:
        raise ValueError(f"{k} scans pending, more than the delay of {delay} allows")
    if not np.isfinite(rows).all() or (np.abs(rows) > INPUT_LIMIT).any():
        raise ValueError("pending holds NaN, infinite or out-of-range values")
    if k and not ((np.diff(at) > 0).all() and at[0] >= presented - delay and at[-1] < presented):
        raise ValueError(
            f"pending_at must rise within the last {delay} of the {presented} scans presented"
        )
    if recent.dtype != np.float64 or recent.ndim != 1 or len(recent) > ALARM_WINDOW:
        raise ValueError(
            f"recent has {recent.dtype} shape {recent.shape}, expected at most "
            f"({ALARM_WINDOW},) float64"
        )
    if not np.isfinite(recent).all():
        raise ValueError("recent holds NaN or infinite novelties")
    return rows, flags, at, recent


def _joined(parts: list[Trace]) -> Trace:
    """One trace of consecutive batches."""
    if len(parts) == 1:
        return parts[0]
    return Trace(
        novelty=np.concatenate([p.novelty for p in parts]),
        winners=np.concatenate([p.winners for p in parts]),
        distance=np.concatenate([p.distance for p in parts]),
        efficacy=np.concatenate([p.efficacy for p in parts]),
    )
