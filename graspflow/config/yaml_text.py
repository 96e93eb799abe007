"""YAML as a config may use it: safe tags only, no key given twice, bounded nesting and size.

YAML itself lets a later key replace an earlier one, nests without limit and lets aliases expand a small
file into an enormous document. In a config each of these is a mistake or an attack, so each is refused
with the line it starts on.
"""

from __future__ import annotations

from typing import Any

import yaml

MAX_DEPTH = 64  # a graspflow config nests about six levels deep
MAX_VALUES = 100_000  # the scalars, lists and mappings of the document with its aliases expanded


class YamlRefused(Exception):
    """Valid YAML that a config may not be: ``line`` is 1-based, or None for the whole document."""

    def __init__(self, problem: str, line: int | None = None):
        super().__init__(problem)
        self.problem = problem
        self.line = line


class _ConfigLoader(yaml.SafeLoader):
    def __init__(self, stream):
        super().__init__(stream)
        self._depth = 0

    def compose_node(self, parent, index):
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise YamlRefused(f"nested more than {MAX_DEPTH} levels deep", self.peek_event().start_mark.line + 1)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node, deep=False):
        first_line: dict[Any, int] = {}
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue  # '<<: *defaults' may be overridden key by key, as YAML's merge keys are meant to be
            key = self.construct_object(key_node, deep=True)
            try:
                earlier = first_line.get(key)
            except TypeError:  # an unhashable key: SafeLoader refuses it with its own message
                break
            if earlier is not None:
                raise YamlRefused(f"key {key!r} is given twice (first on line {earlier})", key_node.start_mark.line + 1)
            first_line[key] = key_node.start_mark.line + 1
        return super().construct_mapping(node, deep=deep)


def load_yaml(text: str) -> Any:
    """The document in ``text``; :class:`YamlRefused` or :class:`yaml.YAMLError` say why it cannot be a config."""
    document = yaml.load(text, Loader=_ConfigLoader)  # a SafeLoader: no arbitrary objects
    _check_size(document)
    return document


def _check_size(document: Any) -> None:
    """Count the values with every alias expanded; a self-referencing alias stops at the cap as well."""
    stack, count = [document], 0
    while stack:
        value = stack.pop()
        count += 1
        if count > MAX_VALUES:
            raise YamlRefused(f"the document expands to more than {MAX_VALUES:,} values (through aliases?)")
        if isinstance(value, dict):
            stack.extend(value.keys())
            stack.extend(value.values())
        elif isinstance(value, list):
            stack.extend(value)
