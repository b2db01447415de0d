"""Finding components by name: built-ins, installed plugins and a user's own files.

A *kind* names a component class.  It is one of

* a built-in name (``"pi"``, ``"reheat"``, ``"ipfc"``; :func:`builtin_names`);
* a plugin name registered by an installed package through the ``agclab.components``
  entry-point group (as pytest plugins register), e.g. in its ``pyproject.toml``::

      [project.entry-points."agclab.components"]
      my-pi = "my_package.controllers:MyPI"

* ``path/to/file.py:ClassName``: a class in a Python file (imported once);
* ``package.module:ClassName``: a class in an importable module.

:func:`resolve` checks that the class plays the expected role (a controller where a
controller is asked for) and raises :class:`~agclab.errors.ComponentError` with the list
of valid names otherwise.
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
from pathlib import Path

from ..errors import ComponentError
from .base import Component, Role

__all__ = ["ENTRY_POINT_GROUP", "builtin", "builtin_names", "builtin_classes", "builtin_class_names",
           "builtin_attribute", "is_builtin", "plugin_names",
           "resolve", "names", "spec_of"]

#: The entry-point group installed packages use to register components.
ENTRY_POINT_GROUP = "agclab.components"

_BUILTIN: dict[Role, dict[str, str]] = {
    Role.CONTROLLER: {
        "none": "agclab.components.controllers.none:NoControl",
        "i": "agclab.components.controllers.i:I",
        "pi": "agclab.components.controllers.pi:PI",
        "pid": "agclab.components.controllers.pid:PID",
        "fpid": "agclab.components.controllers.fpid:FPID",
        "fopid": "agclab.components.controllers.fopid:FOPID",
        "tid": "agclab.components.controllers.tid:TID",
        "pidn": "agclab.components.controllers.pidn:PIDN",
        "fpid3": "agclab.components.controllers.fpid3:FPID3",
    },
    Role.UNIT: {
        "reheat": "agclab.components.units.reheat:Reheat",
        "nonreheat": "agclab.components.units.nonreheat:NonReheat",
        "hydro": "agclab.components.units.hydro:Hydro",
        "gas": "agclab.components.units.gas:Gas",
    },
    Role.FACTS: {
        "ipfc": "agclab.components.facts.ipfc:IPFC",
        "tcsc": "agclab.components.facts.tcsc:TCSC",
        "sssc": "agclab.components.facts.sssc:SSSC",
        "tcps": "agclab.components.facts.tcps:TCPS",
        "upfc": "agclab.components.facts.upfc:UPFC",
    },
    Role.AREA: {"power-system": "agclab.components.area:PowerSystem"},
    Role.LINE: {"tie-line": "agclab.components.tieline:TieLine"},
    Role.MODIFIER: {
        "grc": "agclab.components.nonlinear.grc:GRC",
        "deadband": "agclab.components.nonlinear.deadband:Deadband",
        "delay": "agclab.components.nonlinear.delay:Delay",
    },
    Role.STORAGE: {
        "bess": "agclab.components.storage.bess:BESS",
        "smes": "agclab.components.storage.smes:SMES",
        "rfb": "agclab.components.storage.rfb:RFB",
        "ces": "agclab.components.storage.ces:CES",
    },
    Role.SOURCE: {
        "wind": "agclab.components.sources.wind:Wind",
        "pv": "agclab.components.sources.pv:PV",
    },
}

_FILES: dict[str, object] = {}
#: how each class resolved from a file, a module or a plugin was named (for spec_of)
_LABELS: dict[type, str] = {}


def _load(target: str, what: str) -> type:
    mod_name, _, cls_name = target.rpartition(":")
    try:
        mod = importlib.import_module(mod_name)
    except ImportError as exc:
        raise ComponentError(f"{what}: cannot import module {mod_name!r} ({exc})") from None
    try:
        return getattr(mod, cls_name)
    except AttributeError:
        raise ComponentError(f"{what}: module {mod_name!r} has no class {cls_name!r}") from None


def builtin(role: Role, name: str) -> type:
    """The built-in class of ``name`` for ``role``."""
    return _load(_BUILTIN[role][name], f"built-in {role.value} {name!r}")


def builtin_names(role: Role) -> tuple[str, ...]:
    """The built-in names of ``role``, in the registry's order (what CLI choices list)."""
    return tuple(_BUILTIN[role])


def builtin_classes(role: Role) -> tuple[type, ...]:
    """The built-in classes of ``role``, in the registry's order."""
    return tuple(builtin(role, n) for n in _BUILTIN[role])


def builtin_class_names(role: Role) -> tuple[str, ...]:
    """The class names of the built-ins of ``role`` (``"FPID"``), read from the registry's
    lines without importing them: what the role's package and :mod:`agclab` export."""
    return tuple(t.rpartition(":")[2] for t in _BUILTIN[role].values())


def builtin_attribute(roles, module: str, name: str) -> type:
    """A package's attribute ``name`` looked up among the built-in classes of ``roles``
    (the package's ``__getattr__``): so that a built-in is one file plus one line of
    the registry, with no list of imports to extend."""
    for role in roles:
        for n, target in _BUILTIN[role].items():
            if target.rpartition(":")[2] == name:
                return builtin(role, n)
    raise AttributeError(f"module {module!r} has no attribute {name!r}")


def is_builtin(cls: type) -> bool:
    """Whether ``cls`` is one of agclab's built-in components (a line of the registry)."""
    target = f"{getattr(cls, '__module__', '')}:{getattr(cls, '__qualname__', '')}"
    return any(target == t for table in _BUILTIN.values() for t in table.values())


def _entry_points():
    from importlib.metadata import entry_points

    try:
        return list(entry_points(group=ENTRY_POINT_GROUP))
    except Exception:  # pragma: no cover - a broken installed distribution
        return []


def plugin_names(role: Role | None = None) -> tuple[str, ...]:
    """Names registered through the ``agclab.components`` entry points (optionally of one role)."""
    out = []
    for ep in _entry_points():
        if role is None:
            out.append(ep.name)
            continue
        try:
            cls = ep.load()
        except Exception:
            continue
        if isinstance(cls, type) and issubclass(cls, Component) and cls.role is role:
            out.append(ep.name)
    return tuple(out)


def names(role: Role) -> tuple[str, ...]:
    """Every name :func:`resolve` accepts for ``role`` (built-ins, then plugins)."""
    return builtin_names(role) + tuple(n for n in plugin_names(role) if n not in _BUILTIN[role])


def _import_file(path: Path):
    key = str(path.resolve())
    mod = _FILES.get(key)
    if mod is not None:
        return mod
    if not path.is_file():
        raise ComponentError(f"component file {str(path)!r} does not exist")
    name = "agclab_user_" + "".join(c if c.isalnum() else "_" for c in key)
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise ComponentError(f"cannot import {str(path)!r}: not a Python file")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    try:
        spec.loader.exec_module(mod)
    except ComponentError as exc:
        sys.modules.pop(name, None)
        raise ComponentError(f"{path}: {exc}") from None
    except Exception as exc:
        sys.modules.pop(name, None)
        raise ComponentError(f"cannot import {str(path)!r}: {type(exc).__name__}: {exc}") from None
    _FILES[key] = mod
    return mod


def _check_class(cls, role: Role, text: str) -> type:
    if not (isinstance(cls, type) and issubclass(cls, Component)):
        raise ComponentError(f"{text!r} is not an agclab component class (subclass "
                             f"agclab.components.{_ROLE_BASE[role]})")
    if cls.role is not role:
        raise ComponentError(f"{text!r} is a {cls.role.value} component, not a {role.value}")
    if cls.equations is Component.equations:
        raise ComponentError(f"component {cls.__qualname__} ({text}) defines no equations(self, p, x, u, dx, y)")
    return cls


_ROLE_BASE = {Role.CONTROLLER: "Controller", Role.UNIT: "GeneratingUnit", Role.FACTS: "Facts",
              Role.STORAGE: "Storage", Role.SOURCE: "Source", Role.AREA: "AreaDynamics",
              Role.LINE: "TieLineDynamics", Role.MODIFIER: "Modifier"}


def resolve(role: Role, kind) -> type:
    """The component class a kind names (see the module docstring).

    Raises
    ------
    ComponentError
        Unknown name (with the valid ones), a file or module that cannot be imported, a
        class of another role.
    """
    if isinstance(kind, type):
        return _check_class(kind, role, kind.__qualname__)
    if not isinstance(kind, str) or not kind.strip():
        raise ComponentError(f"a {role.value} kind must be a name or 'file.py:Class', got {kind!r}")
    text = kind.strip()
    low = text.lower()
    if low in _BUILTIN[role]:
        return builtin(role, low)
    for ep in _entry_points():
        if ep.name == text:
            try:
                cls = ep.load()
            except Exception as exc:
                raise ComponentError(f"plugin {text!r} ({ep.value}) cannot be loaded: "
                                     f"{type(exc).__name__}: {exc}") from None
            _LABELS.setdefault(cls, text)
            return _check_class(cls, role, text)
    if ":" in text:
        where, _, cls_name = text.rpartition(":")
        if not cls_name.isidentifier():
            raise ComponentError(f"{text!r}: {cls_name!r} is not a class name")
        if where.endswith(".py") or "/" in where or "\\" in where:
            mod = _import_file(Path(where))
            try:
                cls = getattr(mod, cls_name)
            except AttributeError:
                have = sorted(n for n, v in vars(mod).items()
                              if isinstance(v, type) and issubclass(v, Component) and v.__module__ == mod.__name__)
                raise ComponentError(f"{where} has no class {cls_name!r}; its components: "
                                     f"{', '.join(have) or 'none'}") from None
            _LABELS.setdefault(cls, text)
            return _check_class(cls, role, text)
        cls = _load(text, text)
        _LABELS.setdefault(cls, text)
        return _check_class(cls, role, text)
    allowed = ", ".join(names(role))
    raise ComponentError(f"unknown {role.value} {text!r}; allowed: {allowed}, or a class of your "
                         f"own as path/to/file.py:ClassName or package.module:ClassName")


def spec_of(cls: type) -> str:
    """The name a class is known by: its built-in name (however it was resolved: a
    built-in asked for as ``agclab.components.units.reheat:Reheat`` is still
    ``reheat``), else the name it was first resolved by (a plugin's, ``file.py:Class``),
    else ``module:Class``."""
    target = f"{cls.__module__}:{cls.__qualname__}"
    for table in _BUILTIN.values():
        for n, t in table.items():
            if t == target:
                return n
    if cls in _LABELS:
        return _LABELS[cls]
    return target
