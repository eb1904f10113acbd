"""Typed YAML for the configuration dataclasses: Drake's yaml_load_typed, with errors that
name the field.

Before Drake parses a file, its node tree is checked against the schema, so that every
mistake is reported with its dotted path (`controller.weights.q11`) and nothing is
silently converted: a mapping field given a scalar (`plant: 3`), a boolean given `yes`,
an unknown key or tag, a list given a scalar. An empty or comment-only file means "all
defaults".
"""

from __future__ import annotations

import dataclasses
import types
import typing
from pathlib import Path

import yaml


class ConfigError(ValueError):
    """A configuration field is invalid; the message names the field, the value and the fix."""


_BOOL_WORDS = ("true", "false")


def _fields(schema):
    """{name: type} of a dataclass or of a Drake config class (which has __fields__)."""
    if dataclasses.is_dataclass(schema):
        hints = typing.get_type_hints(schema)
        return {f.name: hints[f.name] for f in dataclasses.fields(schema)}
    if hasattr(schema, "__fields__"):
        return {f.name: f.type for f in schema.__fields__}
    return None


def _union_args(schema):
    if typing.get_origin(schema) in (typing.Union, types.UnionType):
        return typing.get_args(schema)
    return None


def _where(node):
    return f" (line {node.start_mark.line + 1})"


def _is_null(node):
    return isinstance(node, yaml.ScalarNode) and node.tag == "tag:yaml.org,2002:null"


def _number(text):
    try:
        return float(text)
    except ValueError:
        return None


def _check_scalar(schema, node, path):
    if not isinstance(node, yaml.ScalarNode):
        raise ConfigError(f"{path}: expected a single {schema.__name__}, got a "
                          f"{'list' if isinstance(node, yaml.SequenceNode) else 'mapping'}"
                          f"{_where(node)}")
    tag = node.tag.rsplit(":", 1)[-1]
    if schema is bool and (node.value not in _BOOL_WORDS or tag != "bool"):
        raise ConfigError(f"{path}: {node.value!r} is not a boolean{_where(node)}; write "
                          "true or false")
    if schema in (int, float) and (tag == "bool" or _number(node.value) is None):
        raise ConfigError(f"{path}: {node.value!r} is not a number{_where(node)}")
    if schema is int and not float(node.value).is_integer():
        raise ConfigError(f"{path}: {node.value!r} is not an integer{_where(node)}")
    if schema is str and tag != "str":
        raise ConfigError(f"{path}: {node.value!r} is not a name{_where(node)}; write it "
                          "as text")


def _check_mapping(schema, node, path):
    fields = _fields(schema)
    if not isinstance(node, yaml.MappingNode):
        what = node.value if isinstance(node, yaml.ScalarNode) else "a list"
        raise ConfigError(f"{path or 'the file'}: expected a mapping of {schema.__name__} fields, got "
                          f"{what!r}{_where(node)}; see scenarios/example.yaml")
    seen = {}
    for key_node, value_node in node.value:
        key = key_node.value
        sub = f"{path}.{key}" if path else key
        if key in seen:
            raise ConfigError(f"{sub}: given twice (lines {seen[key]} and "
                              f"{key_node.start_mark.line + 1}); keep one")
        seen[key] = key_node.start_mark.line + 1
        if key not in fields:
            raise ConfigError(f"{sub}: unknown field of {schema.__name__}{_where(key_node)}; "
                              f"known fields: {', '.join(fields)}")
        check_node(fields[key], value_node, sub)


def _local_tag(node):
    return node.tag[1:] if node.tag.startswith("!") and not node.tag.startswith("!!") else None


def mapping_keys(text, path):
    """{key: line} of the mapping at `path` (a tuple of keys) in YAML text, or {}."""
    node = _compose(text, "config")
    for key in path:
        if not isinstance(node, yaml.MappingNode):
            return {}
        node = next((v for k, v in node.value if k.value == key), None)
    if not isinstance(node, yaml.MappingNode):
        return {}
    return {k.value: k.start_mark.line + 1 for k, _ in node.value}


def check_node(schema, node, path, tag_checked=False):
    """Raise ConfigError naming `path` where `node` does not fit `schema`."""
    args = _union_args(schema)
    if args is not None:
        options = [a for a in args if a is not type(None)]
        if _is_null(node):
            if len(options) < len(args):
                return
            raise ConfigError(f"{path}: may not be empty{_where(node)}")
        if len(options) == 1:
            return check_node(options[0], node, path)
        tags = {a.__name__: a for a in options}
        tag = _local_tag(node)
        if tag is not None and tag not in tags:
            raise ConfigError(f"{path}: unknown type !{tag}{_where(node)}; choose one of "
                              + ", ".join(f"!{t}" for t in tags))
        return check_node(tags[tag] if tag else options[0], node, path, tag_checked=True)
    if _local_tag(node) is not None and not tag_checked:
        raise ConfigError(f"{path}: unexpected type tag !{_local_tag(node)}{_where(node)}; this "
                          "field has one type: drop the tag")
    origin = typing.get_origin(schema)
    if origin in (list, typing.List):
        if not isinstance(node, yaml.SequenceNode):
            raise ConfigError(f"{path}: expected a list{_where(node)}")
        (item,) = typing.get_args(schema)
        for k, sub in enumerate(node.value):
            check_node(item, sub, f"{path}[{k}]")
        return
    if _fields(schema) is not None:
        return _check_mapping(schema, node, path)
    if schema in (bool, int, float, str):
        return _check_scalar(schema, node, path)


def _compose(text, name):
    try:
        return yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError(f"{name}: not valid YAML{where}: {problem}") from None


def read_text(filename, what="config"):
    """The file's text, or ConfigError for a missing, unreadable or binary file."""
    path = Path(filename)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise ConfigError(f"{what}: file not found: {filename}") from None
    except IsADirectoryError:
        raise ConfigError(f"{what}: {filename} is a directory, not a YAML file") from None
    except OSError as exc:
        raise ConfigError(f"{what}: cannot read {filename}: {exc.strerror}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise ConfigError(f"{what}: {filename} is not a UTF-8 text file (binary?)") from None
    if "\x00" in text:
        raise ConfigError(f"{what}: {filename} is a binary file, not YAML")
    return text


def load_typed(schema, text, defaults, name="config"):
    """An instance of `schema` from YAML text (fields absent keep `defaults`' values)."""
    from pydrake.common.yaml import yaml_load_typed

    root = _compose(text, name)
    if root is None or _is_null(root):
        return dataclasses.replace(defaults)
    check_node(schema, root, "")
    try:
        return yaml_load_typed(schema=schema, data=text, defaults=defaults)
    except (RuntimeError, ValueError, TypeError) as exc:
        raise ConfigError(f"{name}: {str(exc).splitlines()[0]}") from None


def _tag_choices(schema, value, node):
    """Tag every choice's node with its type (Drake's dump leaves the first alternative of
    a union untagged, as its default), so a reader sees which variant ran."""
    args = _union_args(schema)
    if args is not None:
        if value is None:
            return
        options = [a for a in args if a is not type(None)]
        if len(options) > 1 and _local_tag(node) is None:
            node.tag = f"!{type(value).__name__}"
        schema = type(value) if len(options) > 1 else options[0]
    if isinstance(node, yaml.SequenceNode) and typing.get_origin(schema) in (list, typing.List):
        (item,) = typing.get_args(schema)
        for v, sub in zip(value, node.value):
            _tag_choices(item, v, sub)
        return
    fields = _fields(schema)
    if fields is not None and isinstance(node, yaml.MappingNode):
        for key_node, value_node in node.value:
            if key_node.value in fields:
                _tag_choices(fields[key_node.value], getattr(value, key_node.value),
                             value_node)


# libyaml's parser and emitter where PyYAML has them: the same text, 15 times faster
# (a scenario's dump took 26 ms, 16 of them in pure-Python YAML; every run dumps its own).
# A user's file is still composed by the pure-Python parser, for its error messages.
_FAST_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
_FAST_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)


class _FastTaggedLoader(_FAST_LOADER):
    """Drake's yaml_load_data on libyaml's parser: a tagged mapping is a dict with its tag
    under `_tag`."""


def _tagged_mapping(loader, tag, node):
    result = loader.construct_mapping(node)
    result["_tag"] = tag
    return result


_FastTaggedLoader.add_multi_constructor("", _tagged_mapping)


def load_data(text):
    """The plain data of YAML text that this package wrote (dump_typed), as Drake's
    yaml_load(data=...) gives it (each tag under `_tag`, the root's keys that begin with
    _ dropped), parsed by libyaml: a run records its scenario so, and Drake's pure-Python
    parser took 8 % of a 2 s run."""
    data = yaml.load(text, Loader=_FastTaggedLoader)
    if isinstance(data, dict):
        data = {k: v for k, v in data.items() if not str(k).startswith("_")}
    return data


def dump_typed(config):
    """The config as YAML (Drake's yaml_dump_typed), every choice tagged."""
    from pydrake.common.yaml import yaml_dump_typed
    root = yaml.compose(yaml_dump_typed(config), Loader=_FAST_LOADER)
    if root is None:
        return "{}\n"
    _tag_choices(type(config), config, root)
    return yaml.serialize(root, Dumper=_FAST_DUMPER)
