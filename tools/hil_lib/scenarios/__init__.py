"""The scenarios of the HIL runner, one module per robot (or family of scenarios).

A module of this package is imported by load() (in name order) and provides:
  TARGETS    dict: CMake target name -> path of the binary inside the build tree
  SCENARIOS  list of config.Scenario
  GROUPS     (optional) dict: first part of a --set key -> "plant" or "firmware", for parameter
             groups of its processes beyond the common ones (plant., drive., controller., task.,
             runtime., bus.)
The runner itself knows nothing of a robot: the columns of its logs, its metrics, the lines of
summary.txt and its plots all come from its Scenario.
"""
import importlib
import pkgutil

from hil_lib import config

_loaded = False


def load():
    global _loaded
    if _loaded:
        return
    names = sorted(m.name for m in pkgutil.iter_modules(__path__) if not m.name.startswith("_"))
    for name in names:
        mod = importlib.import_module("%s.%s" % (__name__, name))
        for target, path in getattr(mod, "TARGETS", {}).items():
            if config.TARGETS.get(target, path) != path:
                raise RuntimeError("scenario module %s: target %s already has path %s" %
                                   (name, target, config.TARGETS[target]))
            config.TARGETS[target] = path
        for group, owner in getattr(mod, "GROUPS", {}).items():
            if owner not in ("plant", "firmware"):
                raise RuntimeError("scenario module %s: group %s owned by '%s'" %
                                   (name, group, owner))
            if config.GROUP_OWNER.get(group, owner) != owner:
                raise RuntimeError("scenario module %s: group %s is already %s's" %
                                   (name, group, config.GROUP_OWNER[group]))
            config.GROUP_OWNER[group] = owner
        for s in getattr(mod, "SCENARIOS", []):
            if s.name in config.SCENARIOS:
                raise RuntimeError("scenario %s defined twice (module %s)" % (s.name, name))
            config.SCENARIOS[s.name] = s
    _loaded = True
