//! A strict reader of the flat YAML subset that `map_server` map files use:
//! one `key: value` per line, the value a plain, single- or double-quoted
//! scalar or a flow sequence of scalars (`[x, y, yaw]`); `#` comments, blank
//! lines and a leading `---`. Anything else (indentation, block sequences,
//! nested maps, anchors, tags, block scalars, several documents, a key
//! given twice) is refused with its line, rather than guessed at.

use std::fmt;

/// A scalar as written: its text (quotes removed, escapes resolved) and
/// whether it was quoted (a quoted scalar is a string, never a number).
#[derive(Clone, Debug, PartialEq)]
pub struct Scalar {
    /// The text.
    pub text: String,
    /// Whether it was written in quotes.
    pub quoted: bool,
}

/// The value of one key.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// A scalar.
    Scalar(Scalar),
    /// A flow sequence of scalars.
    Seq(Vec<Scalar>),
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let one = |s: &Scalar| {
            if s.quoted {
                format!("{:?}", s.text)
            } else {
                s.text.clone()
            }
        };
        match self {
            Value::Scalar(s) => f.write_str(&one(s)),
            Value::Seq(items) => {
                let parts: Vec<String> = items.iter().map(one).collect();
                write!(f, "[{}]", parts.join(", "))
            }
        }
    }
}

/// One `key: value` line.
#[derive(Clone, Debug, PartialEq)]
pub struct Entry {
    /// The key.
    pub key: String,
    /// The value.
    pub value: Value,
    /// Its 1-based line.
    pub line: usize,
}

/// Why the text is not in the subset: the 1-based line and what is wrong.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct YamlError {
    /// The line.
    pub line: usize,
    /// What is wrong there.
    pub message: String,
}

fn err(line: usize, message: impl Into<String>) -> YamlError {
    YamlError {
        line,
        message: message.into(),
    }
}

/// Reads the entries of `text`, in file order.
pub fn parse(text: &str) -> Result<Vec<Entry>, YamlError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut entries: Vec<Entry> = Vec::new();
    let mut seen_content = false;
    for (k, raw) in text.lines().enumerate() {
        let line = k + 1;
        let body = strip_comment(raw);
        if body.trim().is_empty() {
            continue;
        }
        if body.trim_end() == "---" && !seen_content {
            seen_content = true;
            continue;
        }
        seen_content = true;
        if body.starts_with([' ', '\t']) {
            return Err(err(
                line,
                "indented line: nested YAML is not supported (map files are flat `key: value` lines)",
            ));
        }
        let body = body.trim_end();
        if body == "---" || body == "..." {
            return Err(err(line, "a second YAML document is not supported"));
        }
        if body.starts_with('-') {
            return Err(err(
                line,
                "a block sequence (`- item`) is not supported; write `key: [a, b, c]`",
            ));
        }
        let Some((key, rest)) = split_key(body) else {
            return Err(err(line, format!("expected `key: value`, found `{body}`")));
        };
        if !is_key(key) {
            return Err(err(
                line,
                format!("`{key}` is not a plain key ([A-Za-z_][A-Za-z0-9_]*)"),
            ));
        }
        let value = parse_value(rest.trim(), line, key)?;
        if let Some(prev) = entries.iter().find(|e| e.key == key) {
            return Err(err(
                line,
                format!("key `{key}` is given twice (first on line {})", prev.line),
            ));
        }
        entries.push(Entry {
            key: key.to_string(),
            value,
            line,
        });
    }
    Ok(entries)
}

/// The line without its comment: a `#` at the start or after whitespace,
/// outside quotes.
fn strip_comment(line: &str) -> &str {
    let bytes = line.as_bytes();
    let mut quote: Option<u8> = None;
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        match quote {
            Some(q) => {
                if c == b'\\' && q == b'"' {
                    i += 1;
                } else if c == q {
                    quote = None;
                }
            }
            None => {
                if c == b'"' || c == b'\'' {
                    quote = Some(c);
                } else if c == b'#' && (i == 0 || bytes[i - 1] == b' ' || bytes[i - 1] == b'\t') {
                    return &line[..i];
                }
            }
        }
        i += 1;
    }
    line
}

/// `key` and the rest after `: ` (or a `:` ending the line).
fn split_key(body: &str) -> Option<(&str, &str)> {
    let bytes = body.as_bytes();
    for (i, &c) in bytes.iter().enumerate() {
        if c == b':' && (i + 1 == bytes.len() || bytes[i + 1] == b' ' || bytes[i + 1] == b'\t') {
            return Some((body[..i].trim_end(), &body[i + 1..]));
        }
    }
    None
}

fn is_key(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

fn parse_value(rest: &str, line: usize, key: &str) -> Result<Value, YamlError> {
    if rest.is_empty() {
        return Err(err(
            line,
            format!("`{key}` has no value (a nested map is not supported)"),
        ));
    }
    if let Some(inner) = rest.strip_prefix('[') {
        let Some(inner) = inner.strip_suffix(']') else {
            return Err(err(
                line,
                format!("`{key}`: a flow sequence must close with `]` on the same line"),
            ));
        };
        if inner.trim().is_empty() {
            return Ok(Value::Seq(Vec::new()));
        }
        let mut items = Vec::new();
        for part in split_items(inner, line, key)? {
            let part = part.trim();
            if part.is_empty() {
                return Err(err(line, format!("`{key}`: an empty item in the sequence")));
            }
            if part.starts_with(['[', '{']) {
                return Err(err(
                    line,
                    format!("`{key}`: nested sequences and maps are not supported"),
                ));
            }
            items.push(scalar(part, line, key)?);
        }
        return Ok(Value::Seq(items));
    }
    Ok(Value::Scalar(scalar(rest, line, key)?))
}

/// The items of a flow sequence's inside, split at commas outside quotes.
fn split_items<'a>(inner: &'a str, line: usize, key: &str) -> Result<Vec<&'a str>, YamlError> {
    let bytes = inner.as_bytes();
    let mut out = Vec::new();
    let mut quote: Option<u8> = None;
    let mut start = 0;
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        match quote {
            Some(q) => {
                if c == b'\\' && q == b'"' {
                    i += 1;
                } else if c == q {
                    quote = None;
                }
            }
            None => match c {
                b'"' | b'\'' => quote = Some(c),
                b',' => {
                    out.push(&inner[start..i]);
                    start = i + 1;
                }
                b'[' | b']' | b'{' | b'}' => {
                    return Err(err(
                        line,
                        format!("`{key}`: nested sequences and maps are not supported"),
                    ));
                }
                _ => {}
            },
        }
        i += 1;
    }
    if quote.is_some() {
        return Err(err(line, format!("`{key}`: an unclosed quote")));
    }
    out.push(&inner[start..]);
    Ok(out)
}

fn scalar(s: &str, line: usize, key: &str) -> Result<Scalar, YamlError> {
    if let Some(inner) = s.strip_prefix('"') {
        let Some(inner) = inner.strip_suffix('"') else {
            return Err(err(line, format!("`{key}`: an unclosed double quote")));
        };
        let mut text = String::new();
        let mut chars = inner.chars();
        while let Some(c) = chars.next() {
            if c == '\\' {
                match chars.next() {
                    Some('"') => text.push('"'),
                    Some('\\') => text.push('\\'),
                    Some('/') => text.push('/'),
                    Some('t') => text.push('\t'),
                    Some('n') => text.push('\n'),
                    other => {
                        return Err(err(
                            line,
                            format!(
                                "`{key}`: the escape `\\{}` is not supported",
                                other.map(String::from).unwrap_or_default()
                            ),
                        ));
                    }
                }
            } else if c == '"' {
                return Err(err(line, format!("`{key}`: text after a closing quote")));
            } else {
                text.push(c);
            }
        }
        return Ok(Scalar { text, quoted: true });
    }
    if let Some(inner) = s.strip_prefix('\'') {
        let Some(inner) = inner.strip_suffix('\'') else {
            return Err(err(line, format!("`{key}`: an unclosed single quote")));
        };
        // '' is the only escape of single-quoted scalars.
        let mut text = String::new();
        let mut chars = inner.chars().peekable();
        while let Some(c) = chars.next() {
            if c == '\'' && chars.next_if_eq(&'\'').is_none() {
                return Err(err(line, format!("`{key}`: text after a closing quote")));
            }
            text.push(c);
        }
        return Ok(Scalar { text, quoted: true });
    }
    if let Some(c) = s.chars().next()
        && "&*!|>%@`{}".contains(c)
    {
        return Err(err(
            line,
            format!(
                "`{key}`: a value starting with `{c}` (anchor, alias, tag, block scalar or map) is not supported"
            ),
        ));
    }
    if s.contains(": ") {
        return Err(err(
            line,
            format!("`{key}`: a nested `key: value` is not supported"),
        ));
    }
    Ok(Scalar {
        text: s.to_string(),
        quoted: false,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(text: &str) -> Value {
        Value::Scalar(Scalar {
            text: text.to_string(),
            quoted: false,
        })
    }

    #[test]
    fn a_map_server_file() {
        let text = "image: map.pgm   # the picture\nresolution: 0.050000\n\
                    origin: [-10.0, -10.0, 0.0]\nnegate: 0\n\
                    occupied_thresh: 0.65\nfree_thresh: 0.196\nmode: 'trinary'\n";
        let e = parse(text).unwrap();
        assert_eq!(e.len(), 7);
        assert_eq!(e[0].value, s("map.pgm"));
        assert_eq!(e[1].line, 2);
        assert_eq!(
            e[2].value,
            Value::Seq(vec![
                Scalar {
                    text: "-10.0".into(),
                    quoted: false
                },
                Scalar {
                    text: "-10.0".into(),
                    quoted: false
                },
                Scalar {
                    text: "0.0".into(),
                    quoted: false
                },
            ])
        );
        assert_eq!(
            e[6].value,
            Value::Scalar(Scalar {
                text: "trinary".into(),
                quoted: true
            })
        );
    }

    #[test]
    fn everything_else_is_refused_with_its_line() {
        for (text, line) in [
            ("a: 1\n  b: 2\n", 2),
            ("a: 1\n- x\n", 2),
            ("a:\n", 1),
            ("a: 1\nnot a pair\n", 2),
            ("a: [1, 2\n", 1),
            ("a: [1, [2]]\n", 1),
            ("a: &x 1\n", 1),
            ("a: 1\na: 2\n", 2),
            ("a: \"x\n", 1),
            ("a: 1\n---\nb: 2\n", 2),
            ("a: b: c\n", 1),
            ("a: {b: 1}\n", 1),
        ] {
            let e = parse(text).unwrap_err();
            assert_eq!(e.line, line, "{text:?}: {}", e.message);
        }
    }

    #[test]
    fn comments_quotes_and_a_document_marker() {
        let e = parse("---\n# comment\n\nimage: \"a #b.pgm\" # c\nname: it's\n").unwrap();
        assert_eq!(
            e[0].value,
            Value::Scalar(Scalar {
                text: "a #b.pgm".into(),
                quoted: true
            })
        );
        assert_eq!(e[0].line, 4);
        assert_eq!(e[1].value, s("it's"));
    }
}
