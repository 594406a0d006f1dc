"""Messages checked against proto/schema.json, the JSON Schema generated
from the Rust types (the package ships a copy). Needs `jsonschema`
(`pip install hrrtc-client[schema]`)."""

from __future__ import annotations

import json
from functools import lru_cache
from importlib import resources
from typing import Any, Dict, List


@lru_cache(maxsize=1)
def schema() -> Dict[str, Any]:
    """The schema document."""
    return json.loads(resources.files(__package__).joinpath("schema.json").read_text())


@lru_cache(maxsize=None)
def _validator(definition: str):
    from jsonschema import Draft202012Validator

    doc = dict(schema())
    if definition not in doc["$defs"]:
        raise KeyError(f"the schema defines no {definition}")
    doc["$ref"] = f"#/$defs/{definition}"
    return Draft202012Validator(doc)


def errors(definition: str, value: Any) -> List[str]:
    """What is wrong with `value` as `$defs/<definition>` (empty: valid)."""
    return [f"{'/'.join(map(str, e.absolute_path)) or '(top)'}: {e.message}"
            for e in _validator(definition).iter_errors(value)]


def message_definition(topic: str) -> str:
    """The definition of a stream topic's message (`x-hrrtc-topics`)."""
    return schema()["x-hrrtc-topics"][topic]


def check(definition: str, value: Any) -> None:
    """Raises ValueError when `value` is not a valid `definition`."""
    found = errors(definition, value)
    if found:
        raise ValueError(f"not a valid {definition}: " + "; ".join(found[:5]))
