"""Helpers of the Python tests: paths, JSON Patch, OpenAPI 3.0 schemas as JSON Schema draft 4."""

import copy
import json
import os
import pathlib

import jsonschema

SOURCE = pathlib.Path(os.environ.get("RLC_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
BINARY = os.environ.get("RLC_BINARY", str(SOURCE / "build/release/server/rlc"))


def load(relative):
    with open(SOURCE / relative, encoding="utf-8") as f:
        return json.load(f)


def small_problem():
    """The paper's example, small enough to solve in about a second: 12 knots, 3 samples."""
    problem = load("examples/compass_gait_robust.json")
    problem["transcription"]["knots"] = 12
    problem["terrain"]["samples"]["count"] = 3
    return problem


def _token(token):
    return token.replace("~1", "/").replace("~0", "~")


def apply_patch(document, patch):
    """RFC 6902 add, replace and remove (what tests/bad_problems.json uses)."""
    document = copy.deepcopy(document)
    for op in patch:
        *parents, last = [_token(t) for t in op["path"].split("/")[1:]]
        target = document
        for part in parents:
            target = target[int(part)] if isinstance(target, list) else target[part]
        key = int(last) if isinstance(target, list) else last
        if op["op"] == "remove":
            del target[key]
        elif op["op"] == "add" and isinstance(target, list):
            target.insert(key, op["value"])
        elif op["op"] in ("add", "replace"):
            target[key] = op["value"]
        else:
            raise ValueError(op)
    return document


def draft4(schema):
    """An OpenAPI 3.0 Schema Object as JSON Schema draft 4: `nullable: true` becomes a type that
    admits null (the one keyword of the dialect draft 4 does not know; the rest is draft 4's)."""
    if isinstance(schema, list):
        return [draft4(s) for s in schema]
    if not isinstance(schema, dict):
        return schema
    out = {k: draft4(v) for k, v in schema.items() if k != "nullable"}
    if schema.get("nullable") is True and "type" in schema:
        out["type"] = [schema["type"], "null"]
    return out


def validator(schema, document=None):
    """A draft-4 validator of `schema`; its $refs resolve in `document` (the OpenAPI document)."""
    resolver = None
    if document is not None:
        resolver = jsonschema.RefResolver("", draft4(document))
    return jsonschema.Draft4Validator(draft4(schema), resolver=resolver)


def pointer_of(error):
    """The JSON pointer of a validation error's instance."""
    return "".join("/" + str(p).replace("~", "~0").replace("/", "~1") for p in error.absolute_path)
