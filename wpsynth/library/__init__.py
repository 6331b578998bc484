"""The primitive library: the HDF5 store, its flag graph and the parallel build of a robot
folder.
"""

from .build import build_library, expand_library, folder_specs
from .database import PrimitiveDatabase, PrimitiveEntry, open_database
from .graph import Edge, FlagGraph, flags_only_library
from .store import write_primitives

__all__ = [
    "Edge",
    "FlagGraph",
    "PrimitiveDatabase",
    "PrimitiveEntry",
    "build_library",
    "expand_library",
    "flags_only_library",
    "folder_specs",
    "open_database",
    "write_primitives",
]
