"""cshell: C-shell simulation, design and fabrication from Python.

A thin ctypes layer over libcshell (include/cshell/*.h): every computation is the library's;
arrays come in and out as numpy arrays; library objects are freed by close(), a `with` block or
garbage collection; a failing call raises cshell.Error (.code = the cs_status, .message = the
library's one-line report) or its subclass for that status. docs/python.md has the reference.
"""
from ._lib import (LIBRARY_PATH, BackendError, Error, FileError, InvalidError, NoMemoryError,
                   NotConvergedError, NotPosdefError, NumericError, ParseError, StalledError,
                   alloc_stats, status_name, version)
from .analysis import Analysis, Loads, Modes
from .design import Design, edit_normalize, generate, import_drawing
from .flatten import Flattening, InverseDesign, flatten, inverse
from .kit import ELEMENT_DTYPE, Kit, KitDesign, kit
from .linkage import STEP_DTYPE, Deployment, Linkage, States, step_dtype
from .optimize import HISTORY_DTYPE, Optimization, optimize
from .plot import plot
from .scenario import Result, RodResult, Scenario, solve
from .surface import SHAPES, Surface

__version__ = version()

__all__ = ["Flattening", "InverseDesign", "flatten", "inverse", "Kit", "KitDesign", "kit", "ELEMENT_DTYPE", "Analysis", "Loads", "Modes", "Design", "Deployment", "Surface", "SHAPES", "import_drawing", "Linkage", "States", "Scenario", "Result", "RodResult", "generate",
           "edit_normalize", "solve", "optimize", "Optimization", "HISTORY_DTYPE", "plot", "alloc_stats",
           "status_name", "version", "Error",
           "InvalidError", "NoMemoryError", "NumericError", "FileError", "ParseError", "BackendError",
           "NotConvergedError", "StalledError", "NotPosdefError", "STEP_DTYPE", "step_dtype", "LIBRARY_PATH"]
