"""UFSS: guidance, navigation, control and parameter identification for AUVs.

Rebuilt from Ozimina & Bierman, "Navigation, Control, and Parameter Identification of an
Unmanned Submersible" (NRL). The numerics live in Rust (``ufss._core``); this package holds the
command line, file I/O, figures and reports.
"""

from __future__ import annotations

from . import data, ud
from .ud import ConventionalFilter, JosephFilter, UDFilter
from .identify import IdentificationResult, identify
from . import logs
from . import vehicle
from .vehicle import SimulationResult, Vehicle, simulate
from .run import RunResult, run
from .campaign import campaign  # the function ufss.campaign(spec, out, ...); modules below it

__all__ = [
    "data",
    "ud",
    "UDFilter",
    "ConventionalFilter",
    "JosephFilter",
    "identify",
    "IdentificationResult",
    "logs",
    "vehicle",
    "Vehicle",
    "simulate",
    "SimulationResult",
    "run",
    "RunResult",
    "campaign",
]
__version__ = "0.1.0"
