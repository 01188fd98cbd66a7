"""The published problem schema (ProblemSchema, solver/problem.cc) against the parser: every
example validates, and the table of bad problems the parser rejects (tests/bad_problems.json) is
rejected by the schema where a schema can say it, naming the same place."""

import glob
import os

import jsonschema
import pytest

import rlc
from support import SOURCE, apply_patch, load, pointer_of, validator

SCHEMA = rlc.problem_schema()
BAD = load("tests/bad_problems.json")


def test_the_schema_is_a_valid_draft_4_schema():
    jsonschema.Draft4Validator.check_schema(validator(SCHEMA).schema)


# Every example file but the catalogue that lists them (examples/catalog.json, no problem itself).
EXAMPLES = sorted(p for p in glob.glob(str(SOURCE / "examples" / "*.json")) if os.path.basename(p) != "catalog.json")


@pytest.mark.parametrize("path", EXAMPLES, ids=os.path.basename)
def test_every_example_validates(path):
    document = load(path)
    problems = [document["base"]] if "base" in document else [document]  # a sweep's base is a problem
    for problem in problems:
        errors = [f"{pointer_of(e)}: {e.message}" for e in validator(SCHEMA).iter_errors(problem)]
        assert errors == []


@pytest.mark.parametrize("case", BAD["cases"], ids=lambda c: c["what"])
def test_bad_problems_are_rejected_by_the_schema_where_it_can_say_so(case):
    document = apply_patch(load(BAD["base"]), case["patch"])
    errors = list(validator(SCHEMA).iter_errors(document))
    if not case["schema"]:
        # A rule relating fields: the schema accepts it (if it learns to say it, flip the flag).
        assert errors == [], [f"{pointer_of(e)}: {e.message}" for e in errors]
        return
    assert errors, "the schema accepts what the parser rejects at " + case["pointer"]
    # The schema's complaint is at the field or at an object that holds it (a missing or unknown
    # key is reported at its object, a per-model size at the root).
    best = jsonschema.exceptions.best_match(errors)
    assert case["pointer"].startswith(pointer_of(best)), (pointer_of(best), best.message)


def test_the_parser_rejects_the_same_table():
    # The binding's parser (ParseProblem through rlc.passive) names the same pointers as the C++
    # test, so the table means the same on both sides.
    base = load(BAD["base"])
    for case in BAD["cases"]:
        with pytest.raises(rlc.InputError) as raised:
            rlc.passive(apply_patch(base, case["patch"]))
        assert raised.value.pointer == case["pointer"], case["what"]


def test_the_model_part_comes_from_the_registry():
    names = [m["name"] for m in rlc.models()]
    model_schemas = SCHEMA["properties"]["model"]["oneOf"]
    assert [s["properties"]["name"]["enum"] for s in model_schemas] == [[n] for n in names]
    assert len(SCHEMA["anyOf"]) == len(names)  # each model's sizes and names
    for model, entry in zip(model_schemas, rlc.models()):
        if entry["kind"] == "parameters":
            assert set(model["properties"]["parameters"]["properties"]) == {p["name"] for p in entry["parameters"]}
        else:  # a described robot: the family's schema is the model part itself
            assert model["properties"].keys() == entry["schema"]["properties"].keys()


def test_per_model_sizes_and_names():
    slip = load("examples/slip_robust.json")
    check = validator(SCHEMA)
    assert list(check.iter_errors(slip)) == []
    # The SLIP's pinned states are its own; the compass gait's names are not.
    wrong = apply_patch(slip, [{"op": "add", "path": "/transcription/pinned_states", "value": ["stance"]}])
    assert list(check.iter_errors(wrong))
    # A compass gait problem that names the SLIP keeps compass-gait parameters: refused.
    mixed = apply_patch(load("examples/compass_gait_rough.json"),
                        [{"op": "add", "path": "/model", "value": {"name": "slip", "parameters": {"mass_leg": 5}}}])
    assert list(check.iter_errors(mixed))
