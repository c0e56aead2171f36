"""Each executable's own params file in config/, generated: what it sets (only values that differ from
their defaults, or that a deployment gives), then every other parameter commented out with its default,
unit and meaning, so a default lives in its settings field alone and a changed default cannot be left
behind in a YAML. ``python -m lrm_nav.tools.params_files`` rewrites them (keeping each file's header
comment and its set values); ``--check`` fails when one is out of date or restates a default."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from lrm_nav.core.settings import parameters
from lrm_nav.executables import EXECUTABLES, params_file, settings_class
from lrm_nav.io.config import SHARED_FILES, read_params
from lrm_nav.tools.interfaces_doc import _value

CONFIG = Path(__file__).resolve().parents[2] / "config"
GENERATED = ("# Generated (python -m lrm_nav.tools.params_files): the values set here differ from their defaults;",
             "# every other parameter is listed commented out with its default (docs/INTERFACES.md has them all):",
             "# uncomment one to tune it, the file stays valid.")


# What GENERATED said before, dropped from a file's header when it is rewritten.
_EARLIER = ("# every other parameter is listed commented out with its default (docs/INTERFACES.md has them all).",)


def same(value, default) -> bool:
    """Whether a YAML value restates ``default`` (lists as tuples, ints as floats, NaN as NaN)."""
    if isinstance(default, tuple):
        if default == () and list(value or []) == [""]:
            return True  # [""]: how a params file writes an empty string list (rcl has no empty arrays)
        return isinstance(value, (list, tuple)) and len(value) == len(default) and \
            all(same(v, d) for v, d in zip(value, default))
    if isinstance(default, bool) or isinstance(value, bool):
        return value is default
    if isinstance(default, (int, float)) and isinstance(value, (int, float)):
        return float(value) == float(default) or (math.isnan(float(value)) and math.isnan(float(default)))
    return value == default


# Shared params files that hold one part's settings for every node (``/**``), generated the same way:
# the chair's envelope, tilt limits and the safety zones. (camera_rig.yaml is the deployment's own: the cameras and mounts.)
SHARED = {"q500m_envelope.yaml": ("lrm_nav.core.q500m", ("DriveSettings", "TiltLimits", "ZoneLimits"))}


def _shared_parameters(name: str) -> list:
    import importlib

    module, classes = SHARED[name]
    return [p for cls in classes for p in parameters(getattr(importlib.import_module(module), cls))]


def _source(executable: str, config) -> tuple:
    """(path, the values it sets, the parameters it may set, its section) of ``executable``'s own params
    file, or of a SHARED file by its name (a ``/**`` section)."""
    if executable in SHARED:
        path = Path(config) / executable
        _, values, _ = read_params([path], "any") if path.exists() else ({}, {}, [])
        return path, values, _shared_parameters(executable), "/**"
    path = Path(config) / params_file(executable)
    values, _, _ = read_params([path], executable) if path.exists() else ({}, {}, [])
    return path, values, parameters(settings_class(executable)), executable


def restated(executable: str, config=CONFIG) -> list:
    """The names in ``executable``'s own params file (or in a SHARED file, by its name) whose value is its
    field's default."""
    _, values, params, _ = _source(executable, config)
    defaults = {p.name: p.default for p in params}
    return [name for name, value in values.items() if name in defaults and same(value, defaults[name])]


def _header(path: Path) -> list:
    lines = path.read_text().splitlines() if path.exists() else []
    head = []
    for line in lines:
        if not line.startswith("#"):
            break
        head.append(line)
    return [line for line in head if line not in GENERATED and line not in _EARLIER]


def _yaml(value) -> str:
    text = _value(value)
    return ".nan" if text == "NaN" else text.replace("NaN", ".nan")


def render(executable: str, config=CONFIG) -> str:
    """The file's text: ``executable``'s own params file, or a SHARED file by its name (a ``/**`` section)."""
    path, own, params, section = _source(executable, config)
    defaults = {p.name: p.default for p in params}
    shared_in = {}  # parameter -> the shared file that sets it
    for name in SHARED_FILES:
        if name == executable:
            continue
        own_part, wild, _ = read_params([Path(config) / name], executable)
        shared_in.update(dict.fromkeys([*own_part, *wild], name))
    kept = {k: v for k, v in own.items() if not (k in defaults and same(v, defaults[k]))}
    # One flow mapping, an entry a line with its comma: any listed default uncommented is a valid file still
    # (a block mapping needs an empty one written "{}", which uncommenting the line below it breaks, and
    # rcl refuses an empty "ros__parameters:").
    lines = _header(path) + list(GENERATED) + [f"{section}:", "  ros__parameters: {"]
    lines += [f"    {name}: {_yaml(tuple(v) if isinstance(v, list) else v)}," for name, v in kept.items()]
    for p in params:
        if p.name in kept:
            continue
        where = f"set in {shared_in[p.name]}" if p.name in shared_in else ""
        unit = f"[{p.unit}] " if p.unit else ""
        note = "; ".join(t for t in (f"{unit}{p.doc}".strip(), where) if t)
        # rcl has no empty arrays: an empty list is written [""], which the settings read as empty.
        default = '[""]' if p.default == () else _yaml(p.default)
        lines.append(f"    # {p.name}: {default}," + (f"  # {note}" if note else ""))
    lines.append("  }")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="fail if a file is out of date; write nothing")
    args = parser.parse_args(argv)
    stale = []
    for executable in [*EXECUTABLES, *SHARED]:
        path = CONFIG / (executable if executable in SHARED else params_file(executable))
        text = render(executable)
        if path.read_text() != text:
            stale.append(path.name)
            if not args.check:
                path.write_text(text)
                print(f"wrote {path}")
    if args.check and stale:
        print(f"out of date: {', '.join(stale)}: run python -m lrm_nav.tools.params_files", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
