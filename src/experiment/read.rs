//! Reading settings: unknown fields refused, with field paths and messages in
//! the page's words instead of serde's.

use crate::core::error::{printable, short, Error, SettingsReason};
use serde::Deserialize;

/// Reads settings from any serde deserializer (a JS object at the wasm
/// boundary, JSON in tests), refusing unknown fields, and says what is wrong in
/// the page's words: the field's path and what it should be, without Rust or
/// serde type names.
///
/// # Errors
/// [`Error::Settings`].
pub fn read<'de, T: Deserialize<'de>, D: serde::Deserializer<'de>>(d: D) -> Result<T, Error>
where
    D::Error: std::fmt::Display,
{
    serde_path_to_error::deserialize(d).map_err(|e| {
        let path = e.path().to_string();
        let path = if path == "." { String::new() } else { path };
        Error::Settings {
            path: printable(&path),
            reason: SettingsReason::Shape(printable(&plain(&e.inner().to_string()))),
        }
    })
}

/// The field names of a settings struct, as serde derives them (for readers,
/// such as serde-wasm-bindgen, that look up the known fields only and so never
/// see an unknown one).
pub fn fields<'de, T: Deserialize<'de>>() -> &'static [&'static str] {
    use serde::de::{self, Visitor};
    #[derive(Debug)]
    struct Stop;
    impl std::fmt::Display for Stop {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str("stop")
        }
    }
    impl std::error::Error for Stop {}
    impl de::Error for Stop {
        fn custom<M: std::fmt::Display>(_: M) -> Self {
            Stop
        }
    }
    struct Probe<'a>(&'a mut &'static [&'static str]);
    impl<'de> de::Deserializer<'de> for Probe<'_> {
        type Error = Stop;
        fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Stop> {
            Err(Stop)
        }
        fn deserialize_struct<V: Visitor<'de>>(
            self,
            _: &'static str,
            fields: &'static [&'static str],
            _: V,
        ) -> Result<V::Value, Stop> {
            *self.0 = fields;
            Err(Stop)
        }
        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes
            byte_buf option unit unit_struct newtype_struct seq tuple tuple_struct map enum
            identifier ignored_any
        }
    }
    let mut found: &'static [&'static str] = &[];
    let _ = T::deserialize(Probe(&mut found));
    found
}

/// Refuses a key that is not one of `known` (`path` is the object's place, "" at the top).
///
/// # Errors
/// [`Error::Settings`] naming the key and the known ones.
pub fn known_keys<'a>(
    path: &str,
    keys: impl IntoIterator<Item = &'a str>,
    known: &'static [&'static str],
) -> Result<(), Error> {
    for k in keys {
        if !known.contains(&k) {
            return Err(Error::Settings {
                path: path.to_owned(),
                reason: SettingsReason::UnknownKey {
                    key: printable(k),
                    known,
                },
            });
        }
    }
    Ok(())
}

/// `` `a`, `b` `` → `a, b`.
fn unquote(s: &str) -> String {
    s.replace('`', "")
}

/// serde's name of an expected type → the page's.
fn kind(expected: &str) -> String {
    let e = expected.trim();
    match e {
        "usize" | "u64" | "u32" | "u16" | "u8" => "a whole number ≥ 0".into(),
        "f64" | "f32" => "a number".into(),
        "a sequence" | "a list" => "a list".into(),
        "a boolean" | "bool" => "true or false".into(),
        "a string" => "text".into(),
        "a tuple of size 2" => "a pair [cell, reward]".into(),
        "a map" => "an object".into(),
        _ if e.starts_with("struct ") => "an object".into(),
        _ if e.starts_with("enum ") || e.starts_with("variant") => "a name".into(),
        _ => unquote(e),
    }
}

/// serde's description of a value received → the page's.
fn received(got: &str) -> String {
    let g = got.trim();
    // serde-wasm-bindgen shows JS values it cannot read as `JsValue(…)`.
    if let Some(inner) = g.strip_prefix("JsValue(") {
        return if inner.starts_with("Object(") {
            "an object".into()
        } else if inner.starts_with("Array(") {
            "a list".into()
        } else if inner.starts_with("Function(") {
            "a function".into()
        } else {
            inner.trim_end_matches(')').replace('"', "'")
        };
    }
    if g == "unit value" || g == "null" {
        return "nothing (null or undefined)".into();
    }
    if let Some(v) = g.strip_prefix("floating point ") {
        let v = unquote(v);
        return v.parse().map_or(v, short);
    }
    for prefix in ["integer ", "boolean ", "string "] {
        if let Some(v) = g.strip_prefix(prefix) {
            return unquote(v);
        }
    }
    match g {
        "map" => "an object".into(),
        "sequence" => "a list".into(),
        _ => unquote(g),
    }
}

/// serde's message → the page's words.
fn plain(msg: &str) -> String {
    let msg = msg.split(" at line ").next().unwrap_or(msg);
    let msg = msg.strip_prefix("Error: ").unwrap_or(msg);
    if let Some(rest) = msg.strip_prefix("unknown field ") {
        let (name, known) = rest.split_once(", expected ").unwrap_or((rest, ""));
        let known = known.trim_start_matches("one of ");
        return format!(
            "unknown setting '{}' (is it misspelt?); the settings are {}",
            unquote(name),
            unquote(known)
        );
    }
    if let Some(rest) = msg.strip_prefix("unknown variant ") {
        let (name, known) = rest.split_once(", expected ").unwrap_or((rest, ""));
        return format!(
            "unknown value '{}'; expected {}",
            unquote(name),
            unquote(known.trim_start_matches("one of "))
        );
    }
    if msg.contains("called on non-object") {
        return "has the wrong shape: expected a list or an object".into();
    }
    if let Some(rest) = msg.strip_prefix("missing field ") {
        return format!("'{}' is required", unquote(rest));
    }
    if let Some(rest) = msg.strip_prefix("invalid length ") {
        let (n, expected) = rest.split_once(", expected ").unwrap_or((rest, ""));
        return format!("expected {}, got {n} entries", kind(expected));
    }
    for prefix in ["invalid type: ", "invalid value: "] {
        if let Some(rest) = msg.strip_prefix(prefix) {
            let (got, expected) = rest
                .split_once(", expected ")
                .unwrap_or((rest, "another value"));
            return format!("expected {}, got {}", kind(expected), received(got));
        }
    }
    unquote(msg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::{Arms, BanditStep, PolicyIteration, Regret};

    fn read_json<T: for<'de> Deserialize<'de>>(s: &str) -> Result<T, Error> {
        read(&mut serde_json::Deserializer::from_str(s))
    }

    #[test]
    fn fields_are_those_serde_reads() {
        assert_eq!(fields::<Arms>(), ["arms", "seed"]);
        assert!(!fields::<Regret>().contains(&"ucb"));
        assert!(fields::<PolicyIteration>().contains(&"env"));
        let e = known_keys("", ["arms", "alhpa"], fields::<Arms>()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "invalid settings: unknown setting 'alhpa' (is it misspelt?); the settings are arms, seed"
        );
    }

    #[test]
    fn settings_errors_are_in_the_pages_words() {
        let cases: [(&str, Error); 6] = [
            (
                r#"{"alhpa": 0.5}"#,
                read_json::<Regret>(r#"{"alhpa": 0.5}"#).unwrap_err(),
            ),
            (
                "1.5 arms",
                read_json::<Arms>(r#"{"arms": 1.5}"#).unwrap_err(),
            ),
            ("-1 arms", read_json::<Arms>(r#"{"arms": -1}"#).unwrap_err()),
            (
                "mode",
                read_json::<PolicyIteration>(r#"{"mode": "fast"}"#).unwrap_err(),
            ),
            (
                "env",
                read_json::<PolicyIteration>(r#"{"env": {"name": "taxi"}}"#).unwrap_err(),
            ),
            (
                "q",
                read_json::<BanditStep>(r#"{"q": {"length": -1}}"#).unwrap_err(),
            ),
        ];
        let expected = [
            "unknown setting 'alhpa' (is it misspelt?)",
            "arms: expected a whole number ≥ 0, got 1.5",
            "arms: expected a whole number ≥ 0, got -1",
            "mode: unknown value 'fast'; expected exact or sampled",
            "env.name: unknown value 'taxi'",
            "q: expected a list, got an object",
        ];
        for ((what, e), want) in cases.iter().zip(expected) {
            assert!(matches!(e, Error::Settings { .. }), "{what}: {e:?}");
            let text = e.to_string();
            assert!(text.contains(want), "{what}: {text}");
            for leak in ["usize", "f64", "struct", "`", "serde", "invalid type"] {
                assert!(!text.contains(leak), "{what}: {text}");
            }
        }
    }
}
