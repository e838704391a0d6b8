"""Adapters at the edge: habsom as a scikit-learn estimator and as a River detector.

Import the submodule you need (``habsom.adapters.sklearn`` needs the ``sklearn`` extra,
``habsom.adapters.river`` the ``river`` extra); this package imports neither.
"""

from __future__ import annotations

__all__: list[str] = []
