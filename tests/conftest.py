"""Settings the whole suite needs before anything imports SciPy."""

from __future__ import annotations

import os

# scikit-learn's estimator checks test array-API input only when SciPy was imported with
# this set; without it they skip those checks.
os.environ.setdefault("SCIPY_ARRAY_API", "1")
