//! Human-friendly pretty JSON: objects one field per line, but short arrays and small flat objects
//! (points `[x, y]`, polygons, trajectory samples) on one line. Field order is the serialisation
//! order of the Rust types, so files read like the documented formats.

use std::fmt;

use serde::de::{self, Deserialize, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::Serialize;

/// Widest line, in characters, that a value is kept on when it could be written inline.
const MAX_INLINE_WIDTH: usize = 100;
/// Deepest value written inline when it fits: a polygon `{"id": …, "vertices": [[x, y], …]}`.
const MAX_INLINE_DEPTH: usize = 3;
/// Spaces per nesting level.
const INDENT: usize = 2;

/// Serialises `value` as pretty JSON ending in a newline. Non-finite floats become `null`, as in
/// `serde_json`.
pub fn to_pretty_json<T: Serialize + ?Sized>(value: &T) -> serde_json::Result<String> {
    let compact = serde_json::to_string(value)?;
    let tree: Node = serde_json::from_str(&compact)?;
    let mut out = String::new();
    write_node(&tree, 0, 0, &mut out);
    out.push('\n');
    Ok(out)
}

/// A JSON value that keeps object fields in document order.
#[derive(Debug, Clone, PartialEq)]
enum Node {
    /// A number, string, boolean or null, already rendered as JSON text.
    Scalar(String),
    Array(Vec<Node>),
    Object(Vec<(String, Node)>),
}

impl Node {
    /// Nesting depth: 0 for scalars, 1 for containers of scalars, and so on.
    fn depth(&self) -> usize {
        match self {
            Node::Scalar(_) => 0,
            Node::Array(items) => 1 + items.iter().map(Node::depth).max().unwrap_or(0),
            Node::Object(fields) => 1 + fields.iter().map(|(_, node)| node.depth()).max().unwrap_or(0),
        }
    }

    fn write_compact(&self, out: &mut String) {
        match self {
            Node::Scalar(text) => out.push_str(text),
            Node::Array(items) => {
                out.push('[');
                for (position, item) in items.iter().enumerate() {
                    if position > 0 {
                        out.push_str(", ");
                    }
                    item.write_compact(out);
                }
                out.push(']');
            }
            Node::Object(fields) => {
                out.push('{');
                for (position, (key, node)) in fields.iter().enumerate() {
                    if position > 0 {
                        out.push_str(", ");
                    }
                    out.push_str(&quoted(key));
                    out.push_str(": ");
                    node.write_compact(out);
                }
                out.push('}');
            }
        }
    }
}

fn quoted(text: &str) -> String {
    serde_json::to_string(text).expect("a string always serialises")
}

/// Writes `node` at nesting `level`; `prefix_width` is the number of characters already on the
/// current line (indentation and key), which counts against [`MAX_INLINE_WIDTH`].
fn write_node(node: &Node, level: usize, prefix_width: usize, out: &mut String) {
    if node.depth() <= MAX_INLINE_DEPTH {
        let mut compact = String::new();
        node.write_compact(&mut compact);
        if prefix_width + compact.chars().count() < MAX_INLINE_WIDTH {
            out.push_str(&compact);
            return;
        }
    }
    let inner = " ".repeat((level + 1) * INDENT);
    let outer = " ".repeat(level * INDENT);
    match node {
        Node::Scalar(text) => out.push_str(text),
        Node::Array(items) => {
            out.push_str("[\n");
            for (position, item) in items.iter().enumerate() {
                out.push_str(&inner);
                write_node(item, level + 1, inner.len(), out);
                out.push_str(if position + 1 < items.len() { ",\n" } else { "\n" });
            }
            out.push_str(&outer);
            out.push(']');
        }
        Node::Object(fields) => {
            out.push_str("{\n");
            for (position, (key, value)) in fields.iter().enumerate() {
                let key = quoted(key);
                out.push_str(&inner);
                out.push_str(&key);
                out.push_str(": ");
                write_node(value, level + 1, inner.len() + key.chars().count() + 2, out);
                out.push_str(if position + 1 < fields.len() { ",\n" } else { "\n" });
            }
            out.push_str(&outer);
            out.push('}');
        }
    }
}

impl<'de> Deserialize<'de> for Node {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer.deserialize_any(NodeVisitor)
    }
}

struct NodeVisitor;

impl<'de> Visitor<'de> for NodeVisitor {
    type Value = Node;

    fn expecting(&self, formatter: &mut fmt::Formatter) -> fmt::Result {
        formatter.write_str("any JSON value")
    }

    fn visit_bool<E: de::Error>(self, value: bool) -> Result<Node, E> {
        Ok(Node::Scalar(value.to_string()))
    }

    fn visit_i64<E: de::Error>(self, value: i64) -> Result<Node, E> {
        Ok(Node::Scalar(value.to_string()))
    }

    fn visit_u64<E: de::Error>(self, value: u64) -> Result<Node, E> {
        Ok(Node::Scalar(value.to_string()))
    }

    fn visit_f64<E: de::Error>(self, value: f64) -> Result<Node, E> {
        serde_json::to_string(&value).map(Node::Scalar).map_err(E::custom)
    }

    fn visit_str<E: de::Error>(self, value: &str) -> Result<Node, E> {
        Ok(Node::Scalar(quoted(value)))
    }

    fn visit_unit<E: de::Error>(self) -> Result<Node, E> {
        Ok(Node::Scalar("null".to_owned()))
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut sequence: A) -> Result<Node, A::Error> {
        let mut items = Vec::new();
        while let Some(item) = sequence.next_element()? {
            items.push(item);
        }
        Ok(Node::Array(items))
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Node, A::Error> {
        let mut fields = Vec::new();
        while let Some((key, value)) = map.next_entry::<String, Node>()? {
            fields.push((key, value));
        }
        Ok(Node::Object(fields))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sample_maps::paper_scenario;
    use crate::scenario::Scenario;

    #[test]
    fn points_stay_on_one_line_and_field_order_is_kept() {
        #[derive(Serialize)]
        struct Sample {
            zeta: [f64; 2],
            alpha: &'static str,
        }
        let text = to_pretty_json(&Sample {
            zeta: [0.5, 1.0],
            alpha: "a\"b",
        })
        .unwrap();
        assert_eq!(text, "{\"zeta\": [0.5, 1.0], \"alpha\": \"a\\\"b\"}\n");
    }

    #[test]
    fn long_values_are_broken_over_lines() {
        let numbers: Vec<f64> = (0..40).map(f64::from).collect();
        let text = to_pretty_json(&serde_json::json!({
            "numbers": numbers,
            "nested": {"deep": {"deeper": {"deepest": [1]}}}
        }))
        .unwrap();
        assert!(text.contains("\"numbers\": [\n    0.0,\n"), "{text}");
        assert!(
            text.contains("\"nested\": {\n    \"deep\": {\"deeper\": {\"deepest\": [1]}}\n  }"),
            "{text}"
        );
    }

    #[test]
    fn round_trips_a_scenario_exactly() {
        let scenario = paper_scenario();
        let text = to_pretty_json(&scenario).unwrap();
        let back: Scenario = serde_json::from_str(&text).unwrap();
        assert_eq!(back, scenario);
        assert!(text
            .lines()
            .all(|line| line.chars().count() <= MAX_INLINE_WIDTH + 20));
    }

    #[test]
    fn non_finite_numbers_become_null() {
        assert_eq!(to_pretty_json(&[f64::NAN, 1.5]).unwrap(), "[null, 1.5]\n");
    }
}
