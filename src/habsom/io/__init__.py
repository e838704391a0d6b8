"""Readers and writers at the edge: robot logs in, novelty out."""

from __future__ import annotations

from habsom.io.csv import Table, read_csv, write_csv

__all__ = ["Table", "read_csv", "write_csv"]
