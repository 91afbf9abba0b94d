"""The project's one YAML loader and the one reader of ROS 2 params files.

Every file users hand us and every config file is read here; each problem is an InputError of
one line naming the file, never a traceback:

- a file above its size limit (config/limits.yaml) is refused before it is read;
- bytes that are not UTF-8 text (a binary file, a Latin-1 file, a NUL byte) are named by the
  byte offset of the first bad one;
- YAML: a key given twice in one mapping is an error (plain PyYAML keeps the later silently),
  and numbers in exponent form such as `1e308` or `2E-3` are floats (YAML 1.2), where
  PyYAML's YAML 1.1 rules read them as strings.
- the text is parsed by libyaml where PyYAML has it (several times faster, same data); a text
  it refuses is parsed again by PyYAML's own parser, whose error message is the one reported.

Every YAML file of the project (worlds, params files, protocols, tables) is read by `read_yaml`
or, for YAML held in a string (e.g. bag metadata), `parse_yaml`. Params files
(`node: {ros__parameters: {...}}`, `/**` for all) go through `read_section`.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from idiotypic_robot.errors import InputError
from idiotypic_robot.paths import config_path, share_dir

ALL_NODES = "/**"
LIMITS_FILE = "limits.yaml"

_FLOAT_TAG = "tag:yaml.org,2002:float"
_MERGE_TAG = "tag:yaml.org,2002:merge"
# YAML 1.2 core-schema floats (exponent without a dot or sign allowed), plus PyYAML's
# sexagesimal and special forms so nothing that parsed as a float before changes.
_FLOAT = re.compile(
    r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
    |[-+]?[0-9][0-9_]*[eE][-+]?[0-9]+
    |[-+]?\.[0-9_]+(?:[eE][-+]?[0-9]+)?
    |[-+]?[0-9][0-9_]*(?::[0-5]?[0-9])+\.[0-9_]*
    |[-+]?\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""",
    re.X,
)


class _DuplicateKey(yaml.YAMLError):
    def __init__(self, key: Any, mark: Any, first: Any) -> None:
        super().__init__(f"key {key!r} given twice (lines {first.line + 1} and {mark.line + 1})")
        self.problem_mark = mark


class _Rules:
    """Duplicate-key errors (the YAML 1.2 exponent floats are the resolvers set below)."""

    def construct_mapping(self, node: yaml.Node, deep: bool = False) -> dict[Any, Any]:
        if isinstance(node, yaml.MappingNode):
            seen: dict[Any, Any] = {}
            for key_node, _value in node.value:
                if key_node.tag == _MERGE_TAG:
                    continue
                key = self.construct_object(key_node, deep=True)
                try:
                    first = seen.get(key)
                except TypeError:  # unhashable key: the base class reports it
                    break
                if first is not None:
                    raise _DuplicateKey(key, key_node.start_mark, first)
                seen[key] = key_node.start_mark
        return super().construct_mapping(node, deep=deep)  # type: ignore[misc]


class _Loader(_Rules, yaml.SafeLoader):
    """SafeLoader with the project's rules (pure Python: its errors are the ones reported)."""


_Loader.yaml_implicit_resolvers = {
    first: [(tag, rx) for tag, rx in resolvers if tag != _FLOAT_TAG]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_Loader.add_implicit_resolver(_FLOAT_TAG, _FLOAT, list("-+0123456789."))
_LOADERS: tuple[type, ...] = (_Loader,)
if getattr(yaml, "__with_libyaml__", False):
    class _CLoader(_Rules, yaml.CSafeLoader):  # type: ignore[misc]
        """The same rules on libyaml's parser."""

    _CLoader.yaml_implicit_resolvers = _Loader.yaml_implicit_resolvers
    _LOADERS = (_CLoader, _Loader)


def decode_text(data: bytes, where: str) -> str:
    """UTF-8 text of `data`; InputError naming the offset of the first byte that is not text."""
    nul = data.find(b"\0")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        if 0 <= nul < exc.start:
            raise InputError(f"{where}: binary file, not text (NUL byte at offset {nul})") \
                from None
        raise InputError(f"{where}: not UTF-8 text (byte 0x{data[exc.start]:02x} at offset "
                         f"{exc.start})") from None
    if nul >= 0:
        raise InputError(f"{where}: binary file, not text (NUL byte at offset {nul})")
    return text


def read_text(path: str | Path, max_bytes: int | None = None, what: str = "file") -> str:
    """The UTF-8 text of `path`, refused with one line if it is larger than `max_bytes`."""
    path = Path(path)
    try:
        size = path.stat().st_size
        if max_bytes is not None and size > max_bytes:
            raise InputError(f"{path}: {what} of {size} bytes is above the limit of "
                             f"{max_bytes} bytes (config/{LIMITS_FILE})")
        data = path.read_bytes()
    except IsADirectoryError:
        raise InputError(f"{path}: is a directory, expected a {what}") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot read ({exc.strerror})") from None
    return decode_text(data, str(path))


def parse_yaml(text: str, where: str) -> Any:
    """YAML text -> Python data with the project's rules; InputError naming `where` and line."""
    for loader in _LOADERS[:-1]:
        try:
            return yaml.load(text, Loader=loader)  # a SafeLoader-rules subclass
        except yaml.YAMLError:
            pass  # parsed again below, for PyYAML's message
    try:
        return yaml.load(text, Loader=_LOADERS[-1])
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        if isinstance(exc, _DuplicateKey):
            problem = str(exc)
        elif mark is not None:
            problem += f", line {mark.line + 1}"
        raise InputError(f"{where}: not valid YAML ({problem})") from None


def read_yaml(path: str | Path, max_bytes: int | None = None, what: str = "YAML file") -> Any:
    """A YAML file read with `read_text` and `parse_yaml`."""
    return parse_yaml(read_text(path, max_bytes, what), str(path))


def named_file(name_or_path: str, folder: str, what: str) -> Path | None:
    """`name_or_path` as a path to a YAML file (InputError if it is no file), or as NAME of
    config/FOLDER/NAME.yaml: that file, or None when there is none (the caller names what
    is known)."""
    candidate = Path(name_or_path)
    if candidate.suffix in (".yaml", ".yml") or candidate.exists():
        if not candidate.is_file():
            raise InputError(f"{what} {name_or_path!r}: no such file")
        return candidate
    path = config_path(folder, f"{name_or_path}.yaml")
    return path if path.is_file() else None


def resolve_named(name_or_path: str, folder: Path, suffix: str) -> Path:
    """The file a world or paratope argument means, as protocols name them: a file that
    exists as given; else FOLDER/NAME (`maze.yaml`) or FOLDER/NAME+suffix (`maze`, `P1`)
    when that is a file; else the argument as a path (its reader names the problem)."""
    given = Path(name_or_path).expanduser()
    if given.is_file() or given.is_absolute() or len(given.parts) != 1:
        return given
    for named in (folder / given.name, folder / f"{given.name}{suffix}"):
        if named.is_file():
            return named
    return given


def named_data_file(name_or_path: str, folder: Path, suffix: str, what: str) -> Path:
    """`resolve_named`, refusing a bare NAME (no suffix, no folder) that names no file, with
    the names FOLDER holds."""
    path = resolve_named(name_or_path, folder, suffix)
    if path.is_file() or Path(name_or_path).suffix or len(Path(name_or_path).parts) != 1:
        return path
    names = sorted(p.name.removesuffix(suffix) for p in folder.glob(f"*{suffix}"))
    raise InputError(f"{what} {name_or_path!r}: no such file, nor a {what} name of {folder} "
                     f"({', '.join(names) or 'none'})")


def resolve_file(value: str, default: Path | None = None) -> Path:
    """A node's file parameter: '' = `default`; relative paths: from the cwd, then share/."""
    if not value:
        if default is None:
            raise InputError("a file parameter is empty")
        return default
    path = Path(value).expanduser()
    if path.is_absolute() or path.exists():
        return path
    shared = share_dir() / path
    return shared if shared.exists() else path


def resolve_named_parameter(parameter: str, value: str, folder: Path, suffix: str) -> Path:
    """A node's file parameter that may also name the file as the CLI and protocols do
    (`world:=maze` or `maze.yaml`: FOLDER/maze.yaml): `resolve_file` (the cwd, then share/)
    when that finds a file, else `resolve_named`; InputError (one line, with FOLDER's names)
    when neither is a file."""
    path = resolve_file(value)
    if path.is_file():
        return path
    named = resolve_named(value, folder, suffix)
    if named.is_file():
        return named
    names = sorted(f.name.removesuffix(suffix) for f in folder.glob(f"*{suffix}"))
    raise InputError(f"parameter {parameter!r}: no such file {value!r}, nor a name of "
                     f"{folder} ({', '.join(names) or 'none'})")


def read_mapping(path: str | Path, keys: set[str] | frozenset[str]) -> dict[str, Any]:
    """A YAML file holding exactly `keys` (unknown or missing key: one line naming it)."""
    doc = read_yaml(path)
    if not isinstance(doc, dict):
        raise InputError(f"{path}: expected a mapping")
    for key in doc:
        if key not in keys:
            raise InputError(f"{path}: unknown key {key!r}")
    missing = sorted(set(keys) - set(doc))
    if missing:
        raise InputError(f"{path}: missing key {missing[0]!r}")
    return doc


def section_names(node: str) -> tuple[str, ...]:
    """The keys of a params file that apply to `node`, weakest first (`/**`, then its own:
    `/**/node` in any namespace, `node` or `/node`)."""
    if node == ALL_NODES:
        return (ALL_NODES,)
    return (ALL_NODES, f"{ALL_NODES}/{node}", node, f"/{node}")


def read_section(path: str | Path, node: str, *, shared: bool = True) -> dict[str, Any]:
    """The `ros__parameters` a params file gives `node`: its `/**` section, overridden by the
    node's own (`/**/node:`, `node:` or `/node:`), as ROS applies them ({} if the file names
    none). `shared=False`: the `node:` section alone (a section that is no node's, such as
    the launcher's `idiotypic_launch`, takes nothing from `/**`)."""
    data = read_yaml(path)
    if data is None:
        return {}
    if not isinstance(data, Mapping):
        raise InputError(f"{path}: expected a mapping of node names")
    values: dict[str, Any] = {}
    for key in section_names(node) if shared else (node,):
        section = data.get(key)
        if section is None:
            continue
        if not isinstance(section, Mapping) or not isinstance(
            section.get("ros__parameters") or {}, Mapping
        ):
            raise InputError(f"{path}: {key}.ros__parameters must be a mapping")
        values.update(section.get("ros__parameters") or {})
    return values
