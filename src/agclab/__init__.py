"""agclab: automatic generation control of interconnected power systems.

Layers (see docs/architecture.md): model description (:mod:`agclab.model`,
:mod:`agclab.config`) -> compiled system (:mod:`agclab.compiled`) -> simulator kernels
(:mod:`agclab.kernel`, :mod:`agclab.simulate`) -> objectives and metrics
(:mod:`agclab.objectives`, :mod:`agclab.metrics`) -> tuners (:mod:`agclab.tuning`) ->
studies, CLI, report and plotting at the edge.
"""

from . import _jit  # noqa: F401  (numba settings; before any kernel is compiled)
from ._version import __version__

from .builtin import load_builtin
from .compiled import CompiledSystem, compile_system
from .config import load_system
from .controllers import ControllerKind, ControllerSpec, DerivativeMode
from .errors import AgclabError, ConfigError, LoadError, OptionError, ParameterError
from .loads import PAPER_SCENARIOS, LoadInterpolation, LoadKind, LoadScenario, load_csv, paper_load, random_load, step_load
from .model import (Area, FactsDevice, FactsKind, RenewableSource, SourceKind, StorageDevice, StorageKind, System,
                    TieLine, Unit, UnitKind, storage_in_every_area,
                    with_storage_options)
from .objectives import Objective
from .renewables import OUSeries, TableSeries, series_csv
from .simulate import PopulationResult, TrajectoryResult, simulate_population, simulate_trajectories
from .units import Units

__all__ = [
    "__version__", "load_builtin", "load_system", "compile_system", "CompiledSystem",
    "ControllerKind", "ControllerSpec", "DerivativeMode", "AgclabError", "ConfigError",
    "LoadError", "OptionError", "ParameterError", "LoadKind", "LoadScenario", "load_csv", "LoadInterpolation",
    "paper_load", "PAPER_SCENARIOS", "random_load", "step_load", "Area", "FactsDevice", "FactsKind", "System",
    "TieLine", "Unit", "UnitKind", "StorageDevice", "StorageKind", "RenewableSource", "SourceKind",
    "storage_in_every_area", "with_storage_options", "OUSeries", "TableSeries", "series_csv", "Objective", "PopulationResult", "TrajectoryResult", "Units",
    "simulate_population", "simulate_trajectories",
]
