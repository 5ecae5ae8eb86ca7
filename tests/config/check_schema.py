#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""docs/experiment.schema.json checked by an independent JSON Schema validator (python3-jsonschema):
it is a valid draft 2020-12 schema, every shipped experiment file and job document (and each
sweep's base) passes it, and documents that winnow refuses for a single field's type, range, enum
or name fail it at that field."""
import glob, json, os, sys

import jsonschema

src = sys.argv[1]
schema = json.load(open(os.path.join(src, "docs/experiment.schema.json")))
jsonschema.Draft202012Validator.check_schema(schema)
validator = jsonschema.Draft202012Validator(schema)

documents = []
for path in sorted(glob.glob(os.path.join(src, "examples/experiments/*.json")) + glob.glob(os.path.join(src, "examples/jobs/*.json"))):
    doc = json.load(open(path))
    if "design" in doc:
        documents.append((path + " (base)", doc["base"]))
    elif "set_id" in doc:
        continue  # a crop set, not a job document
    else:
        documents.append((path, doc))
# The eval example of the README: each line of examples/eval/sets.jsonl over its settings file.
eval_settings = json.load(open(os.path.join(src, "examples/eval/settings.json")))
for i, line in enumerate(open(os.path.join(src, "examples/eval/sets.jsonl"))):
    documents.append((f"examples/eval/sets.jsonl line {i + 1}", {"preset": "small", "crop": json.loads(line), "settings": eval_settings}))
assert len(documents) >= 9, documents
for name, doc in documents:
    errors = sorted(validator.iter_errors(doc), key=str)
    assert not errors, f"{name}: {errors[0].message} at {list(errors[0].path)}"

small = json.load(open(os.path.join(src, "examples/experiments/small.json")))
bad = {
    ("crop", "straw_lenght_m"): 0.1,          # misspelt: no such field
    ("crop", "straw_length_m"): -0.1,         # > 0
    ("crop", "grain_grain_restitution"): 0,   # in [1e-6, 1]
    ("crop", "straw_segments"): 2.5,          # an integer
    ("settings", "lateral"): "open",          # walls or periodic
    ("settings", "threads"): 0,               # in [1, 256]
    ("settings", "snapshot_times_s"): [-1],   # each >= 0
    ("settings", "frequency_hz"): "3.5",      # a number
}
for (section, field), value in bad.items():
    doc = json.loads(json.dumps(small))
    doc[section][field] = value
    errors = list(validator.iter_errors(doc))
    assert errors, f"{section}.{field} = {value!r} passes the schema"
    assert any(section in list(e.path) or section in list(e.absolute_path) for e in errors), (field, [e.message for e in errors])
print(f"schema: {len(documents)} shipped documents pass, {len(bad)} bad ones fail at their field")
