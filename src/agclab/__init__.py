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
from .components.base import Role as _Role
from .components.registry import builtin_attribute as _builtin_attribute
from .components.registry import builtin_class_names as _builtin_class_names
from .controllers import ControllerSpec, DerivativeMode, controller_class, controller_spec
from .errors import AgclabError, ConfigError, LoadError, OptionError, ParameterError
from .loads import PAPER_SCENARIOS, LoadInterpolation, LoadKind, LoadScenario, load_csv, paper_load, random_load, step_load
from .model import (Area, FactsDevice, RenewableSource, StorageDevice, System, TieLine, Unit, storage_in_every_area,
                    with_storage_options)
from .objectives import Objective
from .renewables import OUSeries, TableSeries, series_csv
from .simulate import PopulationResult, TrajectoryResult, simulate_population, simulate_trajectories
from .units import Units

__all__ = [
    "__version__", "load_builtin", "load_system", "compile_system", "CompiledSystem",
    "ControllerSpec", "DerivativeMode", "controller_class", "controller_spec", "AgclabError", "ConfigError",
    "LoadError", "OptionError", "ParameterError", "LoadKind", "LoadScenario", "load_csv", "LoadInterpolation",
    "paper_load", "PAPER_SCENARIOS", "random_load", "step_load", "Area", "FactsDevice", "System",
    "TieLine", "Unit", "StorageDevice", "RenewableSource",
    "storage_in_every_area", "with_storage_options", "OUSeries", "TableSeries", "series_csv", "Objective", "PopulationResult", "TrajectoryResult", "Units",
    "simulate_population", "simulate_trajectories",
]

#: the roles whose built-in classes are kinds (``agclab.FPID``, ``agclab.Reheat``, ``agclab.RFB``)
_KIND_ROLES = (_Role.CONTROLLER, _Role.UNIT, _Role.FACTS, _Role.STORAGE, _Role.SOURCE)
# the built-in component classes, by the registry's lines (agclab.components.registry): a
# new built-in is its file plus its registry line, exported here without an import to add
__all__ += [n for r in _KIND_ROLES for n in _builtin_class_names(r)]


def __getattr__(name: str) -> type:
    return _builtin_attribute(_KIND_ROLES, __name__, name)
