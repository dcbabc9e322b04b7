"""The one YAML loader of job files: safe, fast, strict, and read as users mean it.

:class:`JobLoader` is a subclass of PyYAML's safe loader (libyaml's ``CSafeLoader`` where it is
installed, the pure-Python ``SafeLoader`` otherwise: the same documents, 10-20 times faster). It only
builds plain data (mappings, lists, strings, numbers, booleans, null) and changes these rules of
YAML 1.1 (docs/jobs.md, "How job files are read"):

- plain scalars are resolved as in YAML 1.2's core schema: ``1e-9`` is a float (1.1 reads a
  string), ``017`` is 17 (not octal 15; write ``0o17``), ``1:30`` and ``2024-01-01`` are strings
  (not 90 and a date), ``yes``/``no``/``on``/``off`` are strings (a boolean key refuses them;
  booleans are ``true`` and ``false``), ``1_000`` is a string;
- the tags ``!!binary``, ``!!timestamp``, ``!!set``, ``!!omap``, ``!!pairs`` and merge keys
  (``<<``) are refused;
- a key given twice in one mapping is refused (naming the key and both lines);
- keys must be strings;
- aliases (``*name``, which ``yaml.safe_dump`` writes for a list that appears twice) are read, but a
  document whose aliases expand it beyond :data:`graspplan.limits.MAX_NODES` values is refused (a
  few hundred bytes of nested aliases, "billion laughs", would expand to gigabytes), and so is a
  recursive alias;
- nesting deeper than :data:`graspplan.limits.MAX_DEPTH` is refused.
"""

from __future__ import annotations

import re
from typing import ClassVar

import yaml
from yaml.constructor import ConstructorError, SafeConstructor
from yaml.nodes import MappingNode, SequenceNode

from .limits import MAX_DEPTH, MAX_NODES

try:  # libyaml's parser; the constructor and resolver stay the Python ones below
    from yaml import CSafeLoader as _BaseLoader

    FAST = True
except ImportError:  # pragma: no cover - PyYAML built without libyaml
    from yaml import SafeLoader as _BaseLoader

    FAST = False

_NULL = re.compile(r"^(?:~|null|Null|NULL|)$")
_BOOL = re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$")
_INT = re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$")
_FLOAT = re.compile(r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$")

_STR = "tag:yaml.org,2002:str"
_KEPT_TAGS = ("null", "bool", "int", "float", "str", "seq", "map")


class _JobRules:
    """The rules of the module docstring, mixed into a PyYAML safe loader."""

    def construct_document(self, node):
        _check_shape(node)
        return super().construct_document(node)

    def construct_mapping(self, node, deep=False):
        if not isinstance(node, MappingNode):
            raise ConstructorError(None, None, f"expected a mapping, found {node.id}", node.start_mark)
        seen: dict = {}
        mapping = {}
        for key_node, value_node in node.value:
            key = self.construct_object(key_node, deep=deep)
            if not isinstance(key, str):
                raise ConstructorError(None, None, f"keys must be strings, found {key!r}", key_node.start_mark)
            if key in seen:
                raise DuplicateKeyError(key, seen[key], key_node.start_mark)
            seen[key] = key_node.start_mark.line + 1
            mapping[key] = self.construct_object(value_node, deep=deep)
        return mapping

    def construct_yaml_map(self, node):
        data: dict = {}
        yield data
        data.update(self.construct_mapping(node))

    def construct_yaml_int(self, node):
        value = self.construct_scalar(node)
        try:
            return int(value, 0) if value.startswith(("0o", "0x")) else int(value, 10)
        except ValueError:
            raise ConstructorError(None, None, f"not an integer: {value[:40]!r}", node.start_mark) from None

    def construct_yaml_float(self, node):
        value = self.construct_scalar(node)
        text = value.lower()
        try:
            if text.lstrip("+-") == ".inf":
                return float(text.replace(".inf", "inf"))
            if text == ".nan":
                return float("nan")
            return float(text)
        except ValueError:
            raise ConstructorError(None, None, f"not a number: {value[:40]!r}", node.start_mark) from None


class JobLoader(_JobRules, _BaseLoader):
    """A safe loader with YAML 1.2 core-schema scalars, bounded aliases, no duplicate keys (module docstring)."""

    yaml_implicit_resolvers: ClassVar[dict] = {}
    yaml_constructors: ClassVar[dict] = {}


class PureJobLoader(_JobRules, yaml.SafeLoader):
    """:class:`JobLoader` on the pure-Python parser (the fallback; the tests check both agree)."""


class DuplicateKeyError(ConstructorError):
    """A key given twice in one mapping."""

    def __init__(self, key: str, first_line: int, mark):
        self.key = key
        super().__init__(None, None, f"duplicate key {key!r} (first given at line {first_line})", mark)


for _tag, _regexp, _first in (
    ("bool", _BOOL, "tTfF"),
    ("int", _INT, "-+0123456789"),
    ("float", _FLOAT, "-+0123456789."),
    ("null", _NULL, ["~", "n", "N", ""]),
):
    JobLoader.add_implicit_resolver(f"tag:yaml.org,2002:{_tag}", _regexp, list(_first))
for _name in _KEPT_TAGS:
    _tag = f"tag:yaml.org,2002:{_name}"
    _method = {"int": JobLoader.construct_yaml_int, "float": JobLoader.construct_yaml_float, "map": JobLoader.construct_yaml_map}
    JobLoader.add_constructor(_tag, _method.get(_name, SafeConstructor.yaml_constructors[_tag]))
JobLoader.add_constructor(None, SafeConstructor.construct_undefined)
PureJobLoader.yaml_implicit_resolvers = JobLoader.yaml_implicit_resolvers
PureJobLoader.yaml_constructors = JobLoader.yaml_constructors


def _children(node) -> list:
    if isinstance(node, SequenceNode):
        return list(node.value)
    if isinstance(node, MappingNode):
        return [part for pair in node.value for part in pair]
    return []


def _check_shape(root) -> None:
    """Refuse nesting deeper than MAX_DEPTH, recursive aliases, and documents that aliases expand
    beyond MAX_NODES nodes, before anything is constructed.

    One iterative post-order walk over the composed node graph, each node visited once (a node that
    aliases share is measured once and its expanded size memoised), so neither a "billion laughs"
    graph nor deep nesting can make the check itself slow or overflow.
    """
    done: dict[int, tuple[int, int]] = {}  # id(node) -> (expanded size, height)
    active: set[int] = set()  # the nodes on the current path (an alias back into it is a cycle)
    stack = [(root, False)]
    while stack:
        node, finished = stack.pop()
        key = id(node)
        if finished:
            measured = [done[id(child)] for child in _children(node)]
            size = 1 + sum(m[0] for m in measured)
            height = 1 + max((m[1] for m in measured), default=0)
            active.discard(key)
            if height > MAX_DEPTH:
                raise ConstructorError(None, None, f"nested deeper than {MAX_DEPTH} levels", node.start_mark)
            if size > MAX_NODES:
                raise ConstructorError(None, None, f"aliases expand this document beyond {MAX_NODES} values", node.start_mark)
            done[key] = (size, height)
            continue
        if key in done:
            continue
        if key in active:
            raise ConstructorError(None, None, "a recursive alias (a value that contains itself)", node.start_mark)
        active.add(key)
        stack.append((node, True))
        stack.extend((child, False) for child in _children(node) if id(child) not in done)


def load(text: str, loader_class=None):
    """Plain data from YAML text with :class:`JobLoader` (or ``loader_class``); errors are
    ``yaml.YAMLError`` (or ``RecursionError`` from the pure-Python composer on absurd nesting)."""
    loader = (loader_class or JobLoader)(text)
    try:
        return loader.get_single_data()
    finally:
        loader.dispose()
