"""A stand-in for Gymnasium (not in Debian) with just the surface xacktr touches: gymnasium.Env,
gymnasium.spaces.Box / Discrete, register() and make(). It follows Gymnasium's id rules that
matter here: ids match [namespace/]name[-vN], and make() reads a ':' in an id as "module:name".
test_gymnasium.py imports xacktr with this on sys.path, in a child interpreter."""

import importlib
import re

from . import spaces  # noqa: F401

_ID = re.compile(r"^(?:(?P<namespace>[\w-]+)/)?(?P<name>[\w.-]+?)(?:-v(?P<version>\d+))?$")
registry = {}


class Env:
    metadata = {}


def register(id, entry_point, **kwargs):  # noqa: A002 - Gymnasium's parameter name
    if not _ID.match(id):
        raise ValueError(f"malformed environment id {id!r}")
    registry[id] = (entry_point, kwargs)


def make(id, **kwargs):  # noqa: A002
    if ":" in id:  # Gymnasium: "module:EnvName" imports the module first, then looks the name up
        module, id = id.split(":", 1)
        importlib.import_module(module)
    entry_point, defaults = registry[id]
    return entry_point(**{**defaults, **kwargs})
