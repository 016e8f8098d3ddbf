//! Human-friendly pretty JSON: objects one field per line, but short arrays and small flat objects
//! (points `[x, y]`, polygons, trajectory samples) on one line. Field order is the serialisation
//! order of the Rust types, so files read like the documented formats.

use std::io;

use serde::Serialize;
use serde_json::ser::{CharEscape, CompactFormatter, Formatter};

/// Widest line, in characters, that a value is kept on when it could be written inline.
const MAX_INLINE_WIDTH: usize = 100;
/// Deepest value written inline when it fits: a polygon `{"id": …, "vertices": [[x, y], …]}`.
const MAX_INLINE_DEPTH: usize = 3;
/// Spaces per nesting level.
const INDENT: usize = 2;

/// Serialises `value` as pretty JSON ending in a newline. Non-finite floats become `null`, as in
/// `serde_json`.
pub fn to_pretty_json<T: Serialize + ?Sized>(value: &T) -> serde_json::Result<String> {
    let mut out = Vec::new();
    let mut serializer = serde_json::Serializer::with_formatter(&mut out, InlineFormatter::default());
    value.serialize(&mut serializer)?;
    out.push(b'\n');
    String::from_utf8(out).map_err(serde::ser::Error::custom)
}

/// A value laid out.
struct Laid {
    /// Its text where it stands.
    text: String,
    /// Its text on one line, while that is short and shallow enough for an enclosing value to be
    /// written inline.
    inline: Option<String>,
    /// Nesting depth: 0 for scalars, 1 for containers of scalars, and so on.
    depth: usize,
}

impl Laid {
    fn scalar(text: String) -> Self {
        let inline = (text.chars().count() < MAX_INLINE_WIDTH).then(|| text.clone());
        Laid {
            text,
            inline,
            depth: 0,
        }
    }
}

/// An array or object whose end has not been written yet.
struct Open {
    object: bool,
    level: usize,
    /// Characters before the value on its line (indentation and key).
    prefix_width: usize,
    /// Deepest child so far.
    child_depth: usize,
    /// The value broken over lines, one child per line, so far.
    broken: String,
    /// The value on one line so far; `None` once it cannot be written inline.
    inline: Option<String>,
    children: usize,
    /// The current field's key, quoted.
    key: String,
}

impl Open {
    fn push(&mut self, child: Laid) {
        self.child_depth = self.child_depth.max(child.depth);
        self.broken
            .push_str(if self.children == 0 { "\n" } else { ",\n" });
        self.broken.push_str(&" ".repeat((self.level + 1) * INDENT));
        let key = if self.object { self.key.as_str() } else { "" };
        self.broken.push_str(key);
        if self.object {
            self.broken.push_str(": ");
        }
        self.broken.push_str(&child.text);
        if let (Some(line), Some(child_line)) = (&mut self.inline, child.inline) {
            if self.children > 0 {
                line.push_str(", ");
            }
            if self.object {
                line.push_str(key);
                line.push_str(": ");
            }
            line.push_str(&child_line);
            if 1 + self.child_depth > MAX_INLINE_DEPTH || line.chars().count() >= MAX_INLINE_WIDTH {
                self.inline = None;
            }
        } else {
            self.inline = None;
        }
        self.children += 1;
    }

    fn close(mut self) -> Laid {
        let (open, close) = if self.object { ('{', '}') } else { ('[', ']') };
        self.broken.push('\n');
        self.broken.push_str(&" ".repeat(self.level * INDENT));
        self.broken.push(close);
        let depth = 1 + self.child_depth;
        let inline = self.inline.map(|mut line| {
            line.insert(0, open);
            line.push(close);
            line
        });
        let inline =
            inline.filter(|line| depth <= MAX_INLINE_DEPTH && line.chars().count() < MAX_INLINE_WIDTH);
        let text = match &inline {
            Some(line) if self.prefix_width + line.chars().count() < MAX_INLINE_WIDTH => line.clone(),
            _ => self.broken,
        };
        Laid { text, inline, depth }
    }
}

/// Lays out each array and object when it ends: on one line when it is at most
/// [`MAX_INLINE_DEPTH`] deep and fits within [`MAX_INLINE_WIDTH`], else one child per line.
/// Scalars are written as [`CompactFormatter`] writes them.
#[derive(Default)]
struct InlineFormatter {
    open: Vec<Open>,
    /// The scalar or key being written inside an open value.
    pending: Vec<u8>,
    /// The child value that just ended.
    ended: Option<Laid>,
}

impl InlineFormatter {
    /// Moves what was written to `writer` when no value is open (a scalar document).
    fn flush_scalar<W: ?Sized + io::Write>(&mut self, writer: &mut W) -> io::Result<()> {
        if self.open.is_empty() {
            writer.write_all(&self.pending)?;
            self.pending.clear();
        }
        Ok(())
    }

    fn take_pending(&mut self) -> io::Result<String> {
        String::from_utf8(std::mem::take(&mut self.pending))
            .map_err(|error| io::Error::new(io::ErrorKind::InvalidData, error))
    }

    fn begin(&mut self, object: bool) {
        let (level, prefix_width) = match self.open.last() {
            None => (0, 0),
            Some(parent) => {
                let indent = (parent.level + 1) * INDENT;
                let key = if parent.object {
                    parent.key.chars().count() + 2
                } else {
                    0
                };
                (parent.level + 1, indent + key)
            }
        };
        self.open.push(Open {
            object,
            level,
            prefix_width,
            child_depth: 0,
            broken: String::from(if object { "{" } else { "[" }),
            inline: Some(String::new()),
            children: 0,
            key: String::new(),
        });
    }

    fn end<W: ?Sized + io::Write>(&mut self, writer: &mut W) -> io::Result<()> {
        let Some(open) = self.open.pop() else {
            return Err(io::Error::other("a value ended that was not begun"));
        };
        let laid = open.close();
        if self.open.is_empty() {
            writer.write_all(laid.text.as_bytes())
        } else {
            self.ended = Some(laid);
            Ok(())
        }
    }

    fn end_child(&mut self) -> io::Result<()> {
        let child = match self.ended.take() {
            Some(child) => child,
            None => Laid::scalar(self.take_pending()?),
        };
        match self.open.last_mut() {
            Some(open) => open.push(child),
            None => return Err(io::Error::other("a child ended outside any value")),
        }
        Ok(())
    }
}

/// Scalar methods: written compactly into `pending` (or straight out for a scalar document).
macro_rules! scalar_methods {
    ($($method:ident($type:ty)),* $(,)?) => {
        $(
            fn $method<W: ?Sized + io::Write>(&mut self, writer: &mut W, value: $type) -> io::Result<()> {
                CompactFormatter.$method(&mut self.pending, value)?;
                self.flush_scalar(writer)
            }
        )*
    };
}

impl Formatter for InlineFormatter {
    scalar_methods!(
        write_bool(bool),
        write_i8(i8),
        write_i16(i16),
        write_i32(i32),
        write_i64(i64),
        write_i128(i128),
        write_u8(u8),
        write_u16(u16),
        write_u32(u32),
        write_u64(u64),
        write_u128(u128),
        write_f32(f32),
        write_f64(f64),
        write_number_str(&str),
        write_string_fragment(&str),
        write_char_escape(CharEscape),
        write_raw_fragment(&str),
    );

    fn write_null<W: ?Sized + io::Write>(&mut self, writer: &mut W) -> io::Result<()> {
        CompactFormatter.write_null(&mut self.pending)?;
        self.flush_scalar(writer)
    }

    fn begin_string<W: ?Sized + io::Write>(&mut self, writer: &mut W) -> io::Result<()> {
        CompactFormatter.begin_string(&mut self.pending)?;
        self.flush_scalar(writer)
    }

    fn end_string<W: ?Sized + io::Write>(&mut self, writer: &mut W) -> io::Result<()> {
        CompactFormatter.end_string(&mut self.pending)?;
        self.flush_scalar(writer)
    }

    fn begin_array<W: ?Sized + io::Write>(&mut self, _writer: &mut W) -> io::Result<()> {
        self.begin(false);
        Ok(())
    }

    fn end_array<W: ?Sized + io::Write>(&mut self, writer: &mut W) -> io::Result<()> {
        self.end(writer)
    }

    fn begin_array_value<W: ?Sized + io::Write>(&mut self, _writer: &mut W, _first: bool) -> io::Result<()> {
        Ok(())
    }

    fn end_array_value<W: ?Sized + io::Write>(&mut self, _writer: &mut W) -> io::Result<()> {
        self.end_child()
    }

    fn begin_object<W: ?Sized + io::Write>(&mut self, _writer: &mut W) -> io::Result<()> {
        self.begin(true);
        Ok(())
    }

    fn end_object<W: ?Sized + io::Write>(&mut self, writer: &mut W) -> io::Result<()> {
        self.end(writer)
    }

    fn begin_object_key<W: ?Sized + io::Write>(&mut self, _writer: &mut W, _first: bool) -> io::Result<()> {
        Ok(())
    }

    fn end_object_key<W: ?Sized + io::Write>(&mut self, _writer: &mut W) -> io::Result<()> {
        let key = self.take_pending()?;
        match self.open.last_mut() {
            Some(open) => open.key = key,
            None => return Err(io::Error::other("a key outside any object")),
        }
        Ok(())
    }

    fn begin_object_value<W: ?Sized + io::Write>(&mut self, _writer: &mut W) -> io::Result<()> {
        Ok(())
    }

    fn end_object_value<W: ?Sized + io::Write>(&mut self, _writer: &mut W) -> io::Result<()> {
        self.end_child()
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
    fn breaks_what_is_too_deep_or_too_wide_and_keeps_the_rest_inline() {
        let key = "k".repeat(96);
        let document = serde_json::json!({
            "robots": [{"id": "r\"1", "start": [0.0, -1.5], "goal": [1e300, 2.5e-7]}],
            "deep": [[[[1]]]],
            "long": (0..12).map(|i| f64::from(i) * 10.25).collect::<Vec<_>>(),
            key.clone(): [],
            "nested": {key.clone(): {}}
        });
        let expected = r#"{
  "deep": [
    [[[1]]]
  ],
  "KEY": [
  ],
  "long": [0.0, 10.25, 20.5, 30.75, 41.0, 51.25, 61.5, 71.75, 82.0, 92.25, 102.5, 112.75],
  "nested": {
    "KEY": {
    }
  },
  "robots": [{"goal": [1e+300, 2.5e-7], "id": "r\"1", "start": [0.0, -1.5]}]
}
"#
        .replace("KEY", &key);
        assert_eq!(to_pretty_json(&document).unwrap(), expected);
    }

    #[test]
    fn scalar_documents_are_written_as_they_are() {
        assert_eq!(to_pretty_json(&1.5).unwrap(), "1.5\n");
        assert_eq!(to_pretty_json("a\tb").unwrap(), "\"a\\tb\"\n");
        assert_eq!(to_pretty_json(&Vec::<u8>::new()).unwrap(), "[]\n");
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
