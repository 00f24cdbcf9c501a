//! Signal names and JSON field paths: parsing `TOPIC.FIELD` (e.g. `/actuator.u[1]`),
//! looking a path up in a JSON message, and listing the fields a message has (for errors).

use serde_json::Value;

use crate::{Error, Result};

/// One step of a field path: an object key or a 0-based array index.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Segment {
    /// An object member, `a` in `a.b`.
    Key(String),
    /// An array element, 0-based: `u[1]` is the second element of `u`.
    Index(usize),
}

/// A parsed field path such as `u[1]`, `pose.x` or `m[0][2]`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FieldPath {
    text: String,
    segments: Vec<Segment>,
}

/// Why a field path did not resolve in a message.
#[derive(Debug, Clone, PartialEq)]
pub enum Lookup<'a> {
    /// The value at the path.
    Found(&'a Value),
    /// The path ends before `depth` segments matched.
    Missing,
}

impl FieldPath {
    /// Parses a field path: keys separated by `.`, array indices in brackets (0-based).
    pub fn parse(signal: &str, text: &str) -> Result<Self> {
        let bad = |reason: String| Error::BadSignalName {
            signal: signal.to_string(),
            reason,
        };
        if text.is_empty() {
            return Err(bad(
                "the field after the topic is empty; write TOPIC.FIELD such as `/actuator.u[1]`"
                    .into(),
            ));
        }
        let mut segments = Vec::new();
        let bytes = text.as_bytes();
        let mut i = 0;
        let mut expect_key = true;
        while i < bytes.len() {
            match bytes[i] {
                b'[' => {
                    let close = text[i..].find(']').map(|c| c + i).ok_or_else(|| {
                        bad(format!("unclosed `[` at character {} of `{text}`", i + 1))
                    })?;
                    let index_text = &text[i + 1..close];
                    let index = index_text.parse::<usize>().map_err(|_| {
                        bad(format!(
                            "array index `{index_text}` is not a non-negative integer \
                             (indices are 0-based, e.g. `u[0]`)"
                        ))
                    })?;
                    segments.push(Segment::Index(index));
                    i = close + 1;
                    expect_key = false;
                }
                b'.' => {
                    if expect_key {
                        return Err(bad(format!("empty key in `{text}`")));
                    }
                    i += 1;
                    expect_key = true;
                }
                _ => {
                    if !expect_key {
                        return Err(bad(format!(
                            "expected `.` or `[` after `]` at character {} of `{text}`",
                            i + 1
                        )));
                    }
                    let end = text[i..]
                        .find(['.', '['])
                        .map(|e| e + i)
                        .unwrap_or(text.len());
                    segments.push(Segment::Key(text[i..end].to_string()));
                    i = end;
                    expect_key = false;
                }
            }
        }
        if expect_key {
            return Err(bad(format!("`{text}` ends with `.`")));
        }
        Ok(Self {
            text: text.to_string(),
            segments,
        })
    }

    /// The path as written.
    pub fn as_str(&self) -> &str {
        &self.text
    }

    /// The parsed segments.
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// Looks the path up in `value`.
    pub fn lookup<'a>(&self, value: &'a Value) -> Lookup<'a> {
        let mut v = value;
        for seg in &self.segments {
            let next = match seg {
                Segment::Key(k) => v.as_object().and_then(|o| o.get(k)),
                Segment::Index(i) => v.as_array().and_then(|a| a.get(*i)),
            };
            match next {
                Some(n) => v = n,
                None => return Lookup::Missing,
            }
        }
        Lookup::Found(v)
    }
}

/// Splits an MCAP signal name into topic and field path.
///
/// The topic is everything before the first `.` that follows the topic's last `/`:
/// `/actuator.u[1]` is topic `/actuator`, field `u[1]`; `/estimator/gpc.theta[0]` is topic
/// `/estimator/gpc`, field `theta[0]`. So a topic cannot contain `.` in its last segment.
pub fn split_topic(signal: &str) -> Result<(String, FieldPath)> {
    let last_slash = signal.rfind('/').map(|i| i + 1).unwrap_or(0);
    let Some(dot) = signal[last_slash..].find('.').map(|d| d + last_slash) else {
        return Err(Error::BadSignalName {
            signal: signal.to_string(),
            reason: "an MCAP signal is TOPIC.FIELD, e.g. `/actuator.u[1]` or `/plant.x`; \
                     this name has no `.` after its topic"
                .into(),
        });
    };
    let topic = &signal[..dot];
    if topic.is_empty() {
        return Err(Error::BadSignalName {
            signal: signal.to_string(),
            reason: "the topic before `.` is empty; write TOPIC.FIELD such as `/plant.x`".into(),
        });
    }
    let path = FieldPath::parse(signal, &signal[dot + 1..])?;
    Ok((topic.to_string(), path))
}

/// Converts a JSON value to a number. `null` is how JSON writers (serde_json, and Python
/// after our NaN fix-up) store NaN and infinities, so it becomes NaN; anything that is not a
/// number or null is an error carrying the value's text.
pub fn to_number(value: &Value) -> std::result::Result<f64, String> {
    match value {
        Value::Number(n) => n.as_f64().ok_or_else(|| n.to_string()),
        Value::Null => Ok(f64::NAN),
        other => Err(shorten(&other.to_string())),
    }
}

/// Cuts long text for an error message.
pub fn shorten(text: &str) -> String {
    const MAX: usize = 80;
    if text.chars().count() <= MAX {
        text.to_string()
    } else {
        let cut: String = text.chars().take(MAX).collect();
        format!("{cut}...")
    }
}

/// Lists the numeric-looking leaf fields of a message as signal field paths
/// (`x`, `u[0..2]`, `pose.y`), at most 40 entries, for "missing field" errors.
pub fn list_fields(value: &Value) -> String {
    let mut out = Vec::new();
    walk(value, String::new(), &mut out);
    if out.is_empty() {
        return "(none: the message is not a JSON object)".to_string();
    }
    let more = out.len().saturating_sub(40);
    out.truncate(40);
    let mut s = out.join(", ");
    if more > 0 {
        s.push_str(&format!(", ... ({more} more)"));
    }
    s
}

fn walk(value: &Value, prefix: String, out: &mut Vec<String>) {
    match value {
        Value::Object(map) => {
            for (k, v) in map {
                let p = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                walk(v, p, out);
            }
        }
        Value::Array(items) => {
            if items.is_empty() {
                out.push(format!("{prefix}[] (empty)"));
            } else if items.iter().all(|v| !v.is_object() && !v.is_array()) {
                out.push(format!("{prefix}[0..{}]", items.len() - 1));
            } else {
                for (i, v) in items.iter().enumerate().take(8) {
                    walk(v, format!("{prefix}[{i}]"), out);
                }
            }
        }
        _ => {
            if !prefix.is_empty() {
                out.push(prefix);
            }
        }
    }
}

/// Parses a JSON message. Python's `json.dumps` writes NaN and infinities as the bare
/// tokens `NaN`, `Infinity` and `-Infinity`, which are not JSON; if strict parsing fails and
/// such tokens occur outside strings, they are replaced by `null` (read as NaN) and parsing
/// is retried.
pub fn parse_json(data: &[u8]) -> std::result::Result<Value, serde_json::Error> {
    match serde_json::from_slice(data) {
        Ok(v) => Ok(v),
        Err(first) => match replace_nonfinite_tokens(data) {
            Some(fixed) => serde_json::from_slice(&fixed).map_err(|_| first),
            None => Err(first),
        },
    }
}

/// Replaces `NaN`, `Infinity`, `-Infinity` outside JSON strings by `null`; `None` if none.
fn replace_nonfinite_tokens(data: &[u8]) -> Option<Vec<u8>> {
    let mut out = Vec::with_capacity(data.len());
    let mut in_string = false;
    let mut escaped = false;
    let mut changed = false;
    let mut i = 0;
    while i < data.len() {
        let c = data[i];
        if in_string {
            out.push(c);
            if escaped {
                escaped = false;
            } else if c == b'\\' {
                escaped = true;
            } else if c == b'"' {
                in_string = false;
            }
            i += 1;
            continue;
        }
        if c == b'"' {
            in_string = true;
            out.push(c);
            i += 1;
            continue;
        }
        let rest = &data[i..];
        let token: Option<usize> = [&b"-Infinity"[..], b"Infinity", b"NaN"]
            .iter()
            .find(|t| rest.starts_with(t))
            .map(|t| t.len());
        if let Some(len) = token {
            out.extend_from_slice(b"null");
            changed = true;
            i += len;
        } else {
            out.push(c);
            i += 1;
        }
    }
    changed.then_some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splits_topic_and_path() {
        let (t, p) = split_topic("/actuator.u[1]").unwrap();
        assert_eq!(t, "/actuator");
        assert_eq!(p.segments(), &[Segment::Key("u".into()), Segment::Index(1)]);
        let (t, p) = split_topic("/estimator/gpc.theta[0]").unwrap();
        assert_eq!(t, "/estimator/gpc");
        assert_eq!(p.as_str(), "theta[0]");
        let (t, p) = split_topic("/plant.pose.x").unwrap();
        assert_eq!(t, "/plant");
        assert_eq!(
            p.segments(),
            &[Segment::Key("pose".into()), Segment::Key("x".into())]
        );
        let (_, p) = split_topic("/m.a[0][2]").unwrap();
        assert_eq!(
            p.segments(),
            &[
                Segment::Key("a".into()),
                Segment::Index(0),
                Segment::Index(2)
            ]
        );
    }

    #[test]
    fn rejects_bad_names() {
        for bad in [
            "/plant", "/plant.", ".x", "/a.u[", "/a.u[-1]", "/a.u[1]x", "/a.b..c",
        ] {
            assert!(split_topic(bad).is_err(), "{bad} should be rejected");
        }
    }

    #[test]
    fn looks_up_and_lists() {
        let v: Value = serde_json::json!({"u": [1.0, 2.5], "pose": {"x": 3}, "name": "a"});
        let (_, p) = split_topic("/a.u[1]").unwrap();
        assert_eq!(p.lookup(&v), Lookup::Found(&serde_json::json!(2.5)));
        let (_, p) = split_topic("/a.u[2]").unwrap();
        assert_eq!(p.lookup(&v), Lookup::Missing);
        let listed = list_fields(&v);
        assert_eq!(listed, "name, pose.x, u[0..1]");
        assert_eq!(to_number(&serde_json::json!("a")), Err("\"a\"".to_string()));
        assert!(to_number(&Value::Null).unwrap().is_nan());
    }

    #[test]
    fn python_nan_tokens_become_null() {
        let v =
            parse_json(br#"{"s": "NaN inside", "x": NaN, "y": -Infinity, "z": Infinity}"#).unwrap();
        assert_eq!(v["s"], "NaN inside");
        assert!(v["x"].is_null() && v["y"].is_null() && v["z"].is_null());
        assert!(parse_json(b"{\"x\": nope}").is_err());
    }
}
