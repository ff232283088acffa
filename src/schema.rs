//! JSON Schemas of the files bauv reads back: the study files ([`study`]) and a report's
//! `results.json` ([`results`]), derived from the types that parse them (`schemars`), so a
//! field the parser requires is required, a defaulted one optional, `deny_unknown_fields`
//! is `"additionalProperties": false` and a kind is a `oneOf` branch tagged by its `kind`.
//!
//! The schemas check the shape of a file: members, types and tags. What a value must be
//! beyond its type (a positive frequency, a name that is a file name, arrays as long as
//! their axes) is checked by bauv as it reads the file, with the field's path.
//!
//! `bauv schema study|results` prints them; `schemas/*.schema.json` are that output.

use schemars::JsonSchema;
use schemars::generate::{SchemaGenerator, SchemaSettings};
use serde_json::{Map, Value, json};

use crate::kinds::{RESULTS_FORMAT_VERSION, Results};
use crate::study::{HEADER_KEYS, Header};

/// The dialect of both schemas.
const DIALECT: &str = "https://json-schema.org/draft/2020-12/schema";

/// A generator for what a file must be to be read (the deserialize contract).
fn generator() -> SchemaGenerator {
    SchemaSettings::draft2020_12()
        .for_deserialize()
        .into_generator()
}

/// The definition `T` was stored under, taken out of the generator's definitions.
fn take_definition<T: JsonSchema>(generator: &mut SchemaGenerator) -> Map<String, Value> {
    let reference = generator.subschema_for::<T>();
    let name = reference
        .get("$ref")
        .and_then(Value::as_str)
        .and_then(|r| r.strip_prefix("#/$defs/"))
        .map(str::to_string);
    let schema = match name {
        Some(name) => generator
            .definitions_mut()
            .remove(&name)
            .unwrap_or(Value::Null),
        None => reference.to_value(),
    };
    match schema {
        Value::Object(map) => map,
        _ => unreachable!("a struct's schema is an object"),
    }
}

/// The schema of a study file: one `oneOf` branch per kind, each the members every study has
/// (`name`, `title`, `kind`, `vehicle`, `fins`, `weights`, and `$schema`, which bauv accepts
/// and ignores) with the kind's payload, no other member allowed.
pub fn study() -> Value {
    let mut generator = generator();
    let header = take_definition::<Header>(&mut generator);
    let header_properties = header
        .get("properties")
        .and_then(Value::as_object)
        .cloned()
        .unwrap_or_default();
    debug_assert!(
        HEADER_KEYS
            .iter()
            .all(|k| header_properties.contains_key(*k))
    );
    macro_rules! payloads {
        ($($variant:ident $module:ident $tag:literal $spec:ident $results:ident $doc:literal;)*) => {
            [$((
                $tag,
                take_definition::<crate::kinds::$module::$spec>(&mut generator),
            ),)*]
        };
    }
    let kinds = crate::for_each_kind!(payloads);
    let branches: Vec<Value> = kinds
        .into_iter()
        .map(|(tag, mut payload)| {
            let mut properties = header_properties.clone();
            if let Some(Value::Object(own)) = payload.remove("properties") {
                properties.extend(own);
            }
            properties.insert(
                "kind".into(),
                json!({"type": "string", "const": tag, "description": "The study's kind."}),
            );
            let mut required = vec![json!("name"), json!("kind")];
            if let Some(Value::Array(own)) = payload.remove("required") {
                required.extend(own);
            }
            payload.insert("properties".into(), Value::Object(properties));
            payload.insert("required".into(), Value::Array(required));
            payload.insert("additionalProperties".into(), Value::Bool(false));
            payload.insert("title".into(), Value::String(format!("A {tag} study")));
            Value::Object(payload)
        })
        .collect();
    json!({
        "$schema": DIALECT,
        "title": "bauv study file",
        "description": "A study file of bauv (studies/README.md): what `bauv report` computes and draws. One branch per `kind`.",
        "type": "object",
        "required": ["name", "kind"],
        "properties": {"kind": {"enum": crate::kinds::TAGS}},
        "oneOf": branches,
        "$defs": Value::Object(generator.take_definitions(true)),
    })
}

/// The schema of a report's `results.json`: `format_version`
/// ([`RESULTS_FORMAT_VERSION`]) and one `oneOf` branch per kind of [`Results`].
pub fn results() -> Value {
    let mut generator = generator();
    let mut root = take_definition::<Results>(&mut generator);
    let one_of = root.remove("oneOf").unwrap_or(Value::Array(Vec::new()));
    json!({
        "$schema": DIALECT,
        "title": "bauv results.json",
        "description": "The stored results of a report (`bauv report`), read back by `bauv redraw`. One branch per `kind`.",
        "type": "object",
        "required": ["format_version", "kind"],
        "properties": {
            "format_version": {
                "type": "string",
                "const": RESULTS_FORMAT_VERSION,
                "description": "The format of these results; bauv reads this one only."
            },
            "kind": {"enum": crate::kinds::TAGS}
        },
        "oneOf": one_of,
        "$defs": Value::Object(generator.take_definitions(true)),
    })
}

/// A schema as `bauv schema` prints it: indented, keys in order, a final newline.
pub fn to_text(schema: &Value) -> String {
    let mut text = serde_json::to_string_pretty(schema).unwrap_or_default();
    text.push('\n');
    text
}
