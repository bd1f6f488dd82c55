"""Plugins: modules of your own that register tasks (or rewards, architectures, ...), named
once and imported by every command and by every worker of a study.

A plugin is named by

* a module name, ``my_tasks`` or ``my_pkg.tasks`` (installed, or on ``PYTHONPATH``);
* ``module:function``: the module is imported, then the function called with no arguments;
* the path of a Python file (ending in ``.py`` or holding a ``/``), ``examples/my_tasks.py``:
  imported as the module ``my_tasks``. A relative path is taken from the current folder and
  made absolute; the absolute path is what workers are given.

Every process loads, in this order: the entry points of the group ``visreward.plugins``
(installed packages), the names in the ``VISREWARD_PLUGINS`` environment variable
(comma-separated), then the names it is given: ``visreward --plugin``, a study config's
``plugins:``, a work item's ``plugins``. Loading is idempotent: a plugin already loaded in
this process is not imported again, so its registrations happen once.

A study's driver puts its plugins into every work item (:func:`for_workers`); the unit of
work loads them (:func:`load_plugins`) before anything else, in a local pool worker and in
a Ray worker alike. What each plugin registered is part of the provenance of every file the
package writes (:func:`plugin_records`: ``study.json``, a run's ``config.json``, datasets).
"""

from __future__ import annotations

import importlib
import importlib.util
import os
import sys
from collections.abc import Iterable
from dataclasses import asdict, dataclass, field
from importlib import metadata
from pathlib import Path
from types import ModuleType
from typing import Any

from visreward.errors import PluginError

ENTRY_POINT_GROUP = "visreward.plugins"
ENV_VAR = "VISREWARD_PLUGINS"


@dataclass
class PluginRecord:
    """One loaded plugin.

    Attributes:
        plugin: its canonical name (a module name, ``module:function`` or an absolute path).
        source: where it was named (``--plugin``, ``VISREWARD_PLUGINS``, ``study config``,
            ``work item``, ``entry point 'name' of dist``).
        module, file: the imported module and its file.
        registered: what importing it registered, ``{kind: [names]}``, e.g.
            ``{"task": ["mountain-car"]}``.
        root: the ``sys.path`` folder a module plugin was found in (given to workers).
    """

    plugin: str
    source: str
    module: str
    file: str | None
    registered: dict[str, list[str]] = field(default_factory=dict)
    root: str | None = None


_LOADED: dict[str, PluginRecord] = {}
_DISCOVERED = False


def _is_path(name: str) -> bool:
    return name.endswith(".py") or "/" in name or os.sep in name


def canonical(name: str) -> str:
    """A path plugin's absolute path; a module plugin's name as given (stripped)."""
    s = name.strip()
    return str(Path(s).expanduser().resolve()) if _is_path(s) else s


def load_plugins(
    names: Iterable[str] | str = (),
    *,
    source: str = "--plugin",
    search_path: Iterable[str] = (),
) -> list[str]:
    """Import the installed, environment and named plugins not yet loaded in this process.

    Args:
        names: module names, ``module:function`` or ``.py`` paths (one name or several).
        source: where ``names`` come from, recorded with each.
        search_path: folders appended to ``sys.path`` first, where missing (a work item's
            ``plugin_path``: where the driver found its module plugins).

    Returns:
        The canonical names of ``names``, in order.

    Raises:
        PluginError: naming the first plugin that cannot be imported and its error.
    """
    for folder in search_path:
        if folder not in sys.path and Path(folder).is_dir():
            sys.path.append(folder)
    _discover()
    out = []
    for n in [names] if isinstance(names, str) else list(names):
        if not isinstance(n, str) or not n.strip():
            raise PluginError(f"a plugin is a module name or a .py file path, got {n!r}")
        out.append(_load(canonical(n), source))
    return out


def loaded_plugins() -> list[str]:
    """The canonical names of the plugins loaded in this process, in load order."""
    return list(_LOADED)


def plugin_records() -> list[dict[str, Any]]:
    """What :class:`PluginRecord` says of each loaded plugin (for provenance)."""
    return [asdict(r) for r in _LOADED.values()]


def for_workers() -> dict[str, list[str]]:
    """What a work item (:class:`visreward.study.work.WorkItem`) carries so that its worker
    loads this process's plugins: ``plugins`` (canonical names, in load order) and
    ``plugin_path`` (the folders the module plugins were found in, which a worker started
    elsewhere, e.g. by a Ray node, may lack)."""
    roots: list[str] = []
    for r in _LOADED.values():
        if r.root and r.root not in roots:
            roots.append(r.root)
    return {"plugins": loaded_plugins(), "plugin_path": roots}


def _discover() -> None:
    """Load the entry-point and environment plugins, once per process."""
    global _DISCOVERED
    if _DISCOVERED:
        return
    for ep in metadata.entry_points(group=ENTRY_POINT_GROUP):
        dist = ep.dist.name if ep.dist is not None else "an unknown distribution"
        _load(f"{ep.module}:{ep.attr}" if ep.attr else ep.module,
              f"entry point {ep.name!r} of {dist}")
    for n in os.environ.get(ENV_VAR, "").split(","):
        if n.strip():
            _load(canonical(n), ENV_VAR)
    _DISCOVERED = True


def _load(name: str, source: str) -> str:
    if name in _LOADED:
        return name
    from visreward.registry import recording

    with recording() as registered:
        try:
            module, root = _import_file(name) if _is_path(name) else _import_module(name)
        except PluginError:
            raise
        except Exception as exc:
            hint = ""
            mod = name.partition(":")[0]
            if isinstance(exc, ModuleNotFoundError) and exc.name and (
                mod == exc.name or mod.startswith(exc.name + ".")
            ):
                hint = (f"; install it, put its folder on PYTHONPATH, or name its file "
                        f"(--plugin path/to/{mod.rpartition('.')[2]}.py)")
            raise PluginError(
                f"plugin {name!r} (named by {source}) failed to import: "
                f"{type(exc).__name__}: {exc}{hint}"
            ) from exc
    kinds: dict[str, list[str]] = {}
    for kind, entry in registered:
        kinds.setdefault(kind, []).append(entry)
    _LOADED[name] = PluginRecord(
        name, source, module.__name__, getattr(module, "__file__", None), kinds, root
    )
    return name


def _import_module(name: str) -> tuple[ModuleType, str | None]:
    mod, _, attr = name.partition(":")
    if not all(p.isidentifier() for p in mod.split(".")) or (attr and not attr.isidentifier()):
        raise PluginError(
            f"plugin {name!r} is neither a module name (my_tasks, my_pkg.tasks, "
            f"my_pkg.tasks:register) nor a .py file"
        )
    module = importlib.import_module(mod)
    if attr:
        hook = getattr(module, attr, None)
        if not callable(hook):
            raise PluginError(f"plugin {name!r}: module {mod!r} has no function {attr!r}")
        hook()
    file = getattr(module, "__file__", None)
    if not file:
        return module, None
    here = Path(file).resolve()
    if here.name == "__init__.py":
        here = here.parent
    return module, str(here.parents[len(mod.split(".")) - 1])


def _import_file(path: str) -> tuple[ModuleType, None]:
    """Import the file ``path`` as the module named by its stem."""
    p = Path(path)
    if not p.is_file():
        raise PluginError(f"plugin {path!r}: no such file")
    name = p.stem
    existing = sys.modules.get(name)
    if existing is not None:
        file = getattr(existing, "__file__", None)
        if file and Path(file).resolve() == p:
            return existing, None
        raise PluginError(
            f"plugin {path!r}: its module name {name!r} is taken by {file or existing!r}; "
            f"rename the file"
        )
    spec = importlib.util.spec_from_file_location(name, p)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        sys.modules.pop(name, None)
        raise
    _pickle_by_value(module)
    return module, None


def _pickle_by_value(module: ModuleType) -> None:
    """A file plugin cannot be imported by name in a child process (e.g. a
    ``SubprocVecEnv`` env), so its functions and classes are pickled by value."""
    try:
        import cloudpickle
    except ImportError:  # pragma: no cover - a dependency of stable-baselines3
        return
    cloudpickle.register_pickle_by_value(module)
