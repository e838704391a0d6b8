"""Data sets shipped inside the package, so that examples run from any folder.

=========  ==============================================================  ==========
name       file                                                            licence
=========  ==============================================================  ==========
``uci-24`` UCI wall-following robot, 24 sonars (``sensor_readings_24.data``)  CC BY 4.0
``uci-4``  the same log reduced to 4 distances (``sensor_readings_4.data``)   CC BY 4.0
=========  ==============================================================  ==========

Each data set's folder holds its ``README.md`` (what the columns mean, where it comes from)
and ``LICENCE.md``; the files are unchanged copies of the originals.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from habsom.errors import InputError

__all__ = ["DATASETS", "Dataset", "dataset_path"]


@dataclass(frozen=True)
class Dataset:
    """One shipped data set: its file, inside the package, and a line on what it is."""

    folder: str
    file: str
    about: str
    licence: str

    @property
    def path(self) -> Path:
        """Where the file is on this machine."""
        return Path(str(resources.files("habsom.datasets") / self.folder / self.file))

    @property
    def licence_path(self) -> Path:
        """The data set's licence file."""
        return self.path.with_name("LICENCE.md")


#: Name -> shipped data set.
DATASETS: dict[str, Dataset] = {
    "uci-24": Dataset(
        "uci_wall_following",
        "sensor_readings_24.data",
        "UCI wall-following robot: 24 real sonars, 5,456 scans at 9 Hz, four laps of a room",
        "CC BY 4.0 (Freire, Veloso & Barreto 2010, doi:10.24432/C57C8W)",
    ),
    "uci-4": Dataset(
        "uci_wall_following",
        "sensor_readings_4.data",
        "the same UCI log reduced to four distances (front, left, right, back)",
        "CC BY 4.0 (Freire, Veloso & Barreto 2010, doi:10.24432/C57C8W)",
    ),
}


def dataset_path(name: str) -> Path:
    """The file of the shipped data set ``name`` (see :data:`DATASETS`).

    Examples
    --------
    >>> dataset_path("uci-24").name
    'sensor_readings_24.data'
    """
    try:
        return DATASETS[name].path
    except KeyError:
        raise InputError(f"no data set {name!r}; known: {', '.join(DATASETS)}") from None
