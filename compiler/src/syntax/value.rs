//! Span-carrying building blocks of the YAML spec: ordered maps and loosely typed values.

use serde::Deserialize;
use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use serde_saphyr::Spanned;
use std::fmt;
use std::marker::PhantomData;

use crate::source::Span;

/// The byte span of a spanned YAML value.
pub fn span_of<T>(s: &Spanned<T>) -> Span {
    let sp = s.referenced.span();
    let start = sp.byte_offset().unwrap_or(0) as usize;
    let len = sp.byte_len().unwrap_or(0) as usize;
    Span::new(start, start + len.max(1))
}

/// A YAML mapping whose keys are names, kept in file order with the span of every key.
///
/// Duplicate keys are rejected by the YAML reader with a located error before this is built.
#[derive(Debug)]
pub struct OrderedMap<T>(pub Vec<(Spanned<String>, T)>);

impl<T> Default for OrderedMap<T> {
    fn default() -> Self {
        OrderedMap(Vec::new())
    }
}

impl<T> OrderedMap<T> {
    /// Iterates over `(name, name span, value)` in file order.
    pub fn iter(&self) -> impl Iterator<Item = (&str, Span, &T)> {
        self.0
            .iter()
            .map(|(k, v)| (k.value.as_str(), span_of(k), v))
    }

    /// Number of entries.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// True when the map has no entry.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
}

impl<'de, T: Deserialize<'de>> Deserialize<'de> for OrderedMap<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct MapVisitor<T>(PhantomData<T>);
        impl<'de, T: Deserialize<'de>> Visitor<'de> for MapVisitor<T> {
            type Value = OrderedMap<T>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a mapping from names to entries")
            }
            fn visit_unit<E: de::Error>(self) -> Result<Self::Value, E> {
                Ok(OrderedMap(Vec::new()))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut m: A) -> Result<Self::Value, A::Error> {
                let mut v = Vec::new();
                while let Some((k, x)) = m.next_entry::<Spanned<String>, T>()? {
                    v.push((k, x));
                }
                Ok(OrderedMap(v))
            }
        }
        d.deserialize_map(MapVisitor(PhantomData))
    }
}

/// A YAML value where the spec accepts a number, an expression or a list of them.
///
/// Scalars may be numbers (`9.81`) or expression strings (`"35 * pi / 180"`); lists of scalars are
/// vectors and lists of equal-length lists are matrices.
#[derive(Debug, Clone)]
pub enum Value {
    /// A YAML number.
    Number(f64),
    /// A YAML string: an expression in the spec's expression language.
    Text(String),
    /// A YAML sequence.
    List(Vec<Spanned<Value>>),
}

impl Value {
    /// What the value is, for error messages.
    pub fn describe(&self) -> &'static str {
        match self {
            Value::Number(_) => "a number",
            Value::Text(_) => "an expression",
            Value::List(_) => "a list",
        }
    }
}

impl<'de> Deserialize<'de> for Value {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct ValueVisitor;
        impl<'de> Visitor<'de> for ValueVisitor {
            type Value = Value;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number, an expression in quotes, or a list of them")
            }
            fn visit_f64<E: de::Error>(self, x: f64) -> Result<Value, E> {
                Ok(Value::Number(x))
            }
            fn visit_i64<E: de::Error>(self, x: i64) -> Result<Value, E> {
                Ok(Value::Number(x as f64))
            }
            fn visit_u64<E: de::Error>(self, x: u64) -> Result<Value, E> {
                Ok(Value::Number(x as f64))
            }
            fn visit_i128<E: de::Error>(self, x: i128) -> Result<Value, E> {
                Ok(Value::Number(x as f64))
            }
            fn visit_u128<E: de::Error>(self, x: u128) -> Result<Value, E> {
                Ok(Value::Number(x as f64))
            }
            fn visit_str<E: de::Error>(self, x: &str) -> Result<Value, E> {
                Ok(Value::Text(x.to_string()))
            }
            fn visit_string<E: de::Error>(self, x: String) -> Result<Value, E> {
                Ok(Value::Text(x))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut s: A) -> Result<Value, A::Error> {
                let mut v = Vec::new();
                while let Some(x) = s.next_element::<Spanned<Value>>()? {
                    v.push(x);
                }
                Ok(Value::List(v))
            }
        }
        d.deserialize_any(ValueVisitor)
    }
}

impl<T: schemars::JsonSchema> schemars::JsonSchema for OrderedMap<T> {
    fn inline_schema() -> bool {
        true
    }

    fn schema_name() -> std::borrow::Cow<'static, str> {
        format!("Map_of_{}", T::schema_name()).into()
    }

    fn json_schema(generator: &mut schemars::SchemaGenerator) -> schemars::Schema {
        schemars::json_schema!({
            "type": ["object", "null"],
            "additionalProperties": generator.subschema_for::<T>(),
        })
    }
}

impl schemars::JsonSchema for Value {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "Value".into()
    }

    fn json_schema(generator: &mut schemars::SchemaGenerator) -> schemars::Schema {
        schemars::json_schema!({
            "description": "A number, an expression of the spec's expression language (a string), \
                            a list of them (a vector) or a list of equal-length lists (a matrix).",
            "anyOf": [
                { "type": "number" },
                { "type": "string" },
                { "type": "array", "items": generator.subschema_for::<Value>() },
            ],
        })
    }
}
