//! Random and mutated documents thrown at the configuration loader: every one gives a
//! configuration or a clean error, never a panic.

use experiment_runner::{ConfigFormat, ExperimentConfig, RunnerError, Setup};
use proptest::prelude::*;
use serde_json::Value;

/// Parse and check, as the CLI does.
fn load(text: &str, format: ConfigFormat) -> Result<Setup, RunnerError> {
    ExperimentConfig::parse(text, format).and_then(Setup::new)
}

/// JSON pointers of every leaf of the paper configuration.
fn leaf_pointers() -> Vec<String> {
    fn walk(value: &Value, pointer: String, out: &mut Vec<String>) {
        match value {
            Value::Object(map) => map
                .iter()
                .for_each(|(key, child)| walk(child, format!("{pointer}/{key}"), out)),
            Value::Array(items) => items
                .iter()
                .enumerate()
                .for_each(|(idx, child)| walk(child, format!("{pointer}/{idx}"), out)),
            _ => out.push(pointer),
        }
    }
    let mut out = Vec::new();
    walk(
        &serde_json::to_value(ExperimentConfig::paper()).unwrap(),
        String::new(),
        &mut out,
    );
    out
}

fn any_value() -> impl Strategy<Value = Value> {
    prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::from),
        any::<i64>().prop_map(Value::from),
        any::<u64>().prop_map(Value::from),
        (-3i64..3).prop_map(Value::from),
        any::<f64>().prop_map(Value::from),
        prop_oneof![
            Just(0.0),
            Just(-0.0),
            Just(1e-300),
            Just(1e300),
            Just(-1.0),
            Just(0.5),
            Just(1.0)
        ]
        .prop_map(Value::from),
        "[a-z_]{0,8}".prop_map(Value::from),
        prop_oneof![Just("NaN"), Just("inf"), Just("-inf"), Just("1e400")].prop_map(Value::from),
        Just(Value::Array(Vec::new())),
        Just(serde_json::json!({"min": 1.0, "max": 0.0})),
    ]
}

#[derive(Debug, Clone)]
enum Mutation {
    Replace(usize, Value),
    Remove(usize),
    AddField(usize, String, Value),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let n_leaves = leaf_pointers().len();
    prop_oneof![
        4 => (0..n_leaves, any_value()).prop_map(|(idx, value)| Mutation::Replace(idx, value)),
        1 => (0..n_leaves).prop_map(Mutation::Remove),
        1 => (0..n_leaves, "[a-z_]{1,8}", any_value()).prop_map(|(idx, key, value)| Mutation::AddField(idx, key, value)),
    ]
}

fn apply(document: &mut Value, pointers: &[String], mutation: &Mutation) {
    let parent_of = |pointer: &str| {
        pointer
            .rsplit_once('/')
            .map(|(parent, key)| (parent.to_owned(), key.to_owned()))
    };
    match mutation {
        Mutation::Replace(idx, value) => {
            if let Some(slot) = document.pointer_mut(&pointers[*idx]) {
                *slot = value.clone();
            }
        }
        Mutation::Remove(idx) => {
            if let Some((parent, key)) = parent_of(&pointers[*idx]) {
                match document.pointer_mut(&parent) {
                    Some(Value::Object(map)) => {
                        map.remove(&key);
                    }
                    Some(Value::Array(items)) => {
                        if let Ok(position) = key.parse::<usize>()
                            && position < items.len()
                        {
                            items.remove(position);
                        }
                    }
                    _ => {}
                }
            }
        }
        Mutation::AddField(idx, new_key, value) => {
            if let Some((parent, _)) = parent_of(&pointers[*idx])
                && let Some(Value::Object(map)) = document.pointer_mut(&parent)
            {
                map.insert(new_key.clone(), value.clone());
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn random_text_never_panics(text in "\\PC{0,200}") {
        let _ = load(&text, ConfigFormat::Json);
        let _ = load(&text, ConfigFormat::Toml);
    }

    #[test]
    fn mutated_json_documents_load_or_fail_cleanly(mutations in prop::collection::vec(mutation(), 1..4)) {
        let pointers = leaf_pointers();
        let mut document = serde_json::to_value(ExperimentConfig::paper()).unwrap();
        for mutation in &mutations {
            apply(&mut document, &pointers, mutation);
        }
        match load(&document.to_string(), ConfigFormat::Json) {
            Ok(setup) => prop_assert!(setup.trial_samples() >= 1),
            Err(error) => {
                prop_assert!(error.is_input_error(), "{error}");
                prop_assert!(!error.to_string().is_empty());
            }
        }
    }

    #[test]
    fn mutated_toml_text_loads_or_fails_cleanly(
        edits in prop::collection::vec((any::<prop::sample::Index>(), 0usize..3, "[ -~\n]{0,6}"), 1..4),
    ) {
        let mut text = ExperimentConfig::paper().to_toml().unwrap();
        for (position, kind, snippet) in &edits {
            let at = position.index(text.len() + 1);
            let at = (0..=at).rev().find(|&idx| text.is_char_boundary(idx)).unwrap_or(0);
            match kind {
                0 => text.insert_str(at, snippet),
                1 => {
                    let end = (at + snippet.len().max(1)).min(text.len());
                    let end = (end..=text.len()).find(|&idx| text.is_char_boundary(idx)).unwrap_or(text.len());
                    text.replace_range(at..end, "");
                }
                _ => {
                    let end = (at + snippet.len()).min(text.len());
                    let end = (end..=text.len()).find(|&idx| text.is_char_boundary(idx)).unwrap_or(text.len());
                    text.replace_range(at..end, snippet);
                }
            }
        }
        if let Err(error) = load(&text, ConfigFormat::Toml) {
            prop_assert!(error.is_input_error(), "{error}");
        }
    }
}

#[test]
fn every_leaf_replaced_by_nonsense_is_refused_or_valid() {
    // Deterministic sweep: each leaf set to a few typical mistakes.
    let pointers = leaf_pointers();
    for pointer in &pointers {
        for nonsense in [
            Value::from(-1.0),
            Value::from(0),
            Value::from("NaN"),
            Value::Null,
            Value::from(1e300),
        ] {
            let mut document = serde_json::to_value(ExperimentConfig::paper()).unwrap();
            *document.pointer_mut(pointer).unwrap() = nonsense.clone();
            if let Err(error) = load(&document.to_string(), ConfigFormat::Json) {
                assert!(error.is_input_error(), "{pointer} = {nonsense}: {error}");
            }
        }
    }
}
