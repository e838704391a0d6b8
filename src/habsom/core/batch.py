"""``process`` and ``trace`` written once, for every model, over one batch hook.

Both public batch calls of :class:`~habsom.core.protocol.OnlineModel` are the same walk over
a batch: ``trace`` keeps everything a model measured, ``process`` the novelty (and the
winners). A model that derives from :class:`BatchModel` writes only ``_batch``; the
``measure`` flag tells it whether the caller will read the distances and efficacies, so a
model may skip measuring them where nothing else needs them.
"""

from __future__ import annotations

from typing import Any

from numpy.typing import ArrayLike

from habsom.core.protocol import Trace

__all__ = ["BatchModel"]


class BatchModel:
    """A base that gives a model ``process`` and ``trace`` from its ``_batch``."""

    def _batch(self, X: ArrayLike, *, learn: bool, forget: bool, measure: bool) -> Trace:
        """Present the rows of ``X`` in order (learning unless ``learn=False``): the batch's
        :class:`~habsom.core.protocol.Trace`, every row read before its update.

        With ``measure=False`` only ``novelty`` and ``winners`` are read by the caller.
        A batch with any malformed row is refused whole (``InputError``), before any state
        changes.
        """
        raise NotImplementedError

    def process(
        self,
        X: ArrayLike,
        *,
        learn: bool = True,
        forget: bool = True,
        return_winners: bool = False,
    ) -> Any:
        """Present a whole log of scans in order; bit for bit the numbers of a ``step`` loop.

        Parameters
        ----------
        X : array_like of float, shape (n_scans, dim)
        learn, forget : bool, default=True
            As in ``step``, for every row.
        return_winners : bool, default=False
            Also return each row's winner (the unit's row-major index or the node's id).

        Returns
        -------
        novelty : ndarray of float64, shape (n_scans,)
        winners : ndarray of int64, shape (n_scans,)
            Only with ``return_winners=True``.

        Raises
        ------
        InputError
            If any row is malformed; the whole batch is refused before any state changes.
        """
        t = self._batch(X, learn=learn, forget=forget, measure=False)
        return (t.novelty, t.winners) if return_winners else t.novelty

    def trace(self, X: ArrayLike, *, learn: bool = True, forget: bool = True) -> Trace:
        """As :meth:`process`, with each row's winner distance and efficacy beside the novelty.

        Returns
        -------
        Trace
            ``novelty``, ``winners``, ``distance`` (``|x - w_c|``) and ``efficacy`` (the
            winner's), all read before the row's update.
        """
        return self._batch(X, learn=learn, forget=forget, measure=True)
