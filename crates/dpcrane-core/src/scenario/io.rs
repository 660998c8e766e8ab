//! Scenario texts (TOML, JSON): a text gives only what differs from its base.
//!
//! The base is the paper's scenario ([`Scenario::paper`]), or the scenario of the file
//! that the text's top-level `base = "FILE"` names (read by the CLI or Python through
//! [`Scenario::from_text_over_files`]; the core reads no files). A text is merged over
//! its base field by field: every field it writes replaces the base's, `[[obstacles]]`
//! replaces the base's list as a whole (JSON `null` unsets an optional field), and the
//! optional `[planner.robust]` written (even empty) is set over a base without it. One
//! exception keeps a complete file complete: over the paper's scenario, a text that
//! writes `[task]` or `[[obstacles]]` has the paper's wall (`task.obstacle_position`,
//! `task.obstacle_top`) only if it writes those fields itself — `dpcrane scenario` leaves
//! an unset field out, so a scenario without the wall, written and read back, must not
//! gain the paper's. Over a base file there is no exception: the base's wall is the
//! user's own and stays unless the text writes the fields.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use super::{Scenario, FIELDS, MAX_SCENARIO_BYTES};
use crate::error::{Error, Result};
use crate::text::{echo, echo_within, MAX_MESSAGE_CHARS};

/// The syntax of a scenario text.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TextFormat {
    /// TOML (the format `dpcrane scenario` writes).
    Toml,
    /// JSON (the form of `Scenario.to_dict` and plan files).
    Json,
}

impl TextFormat {
    /// `toml` or `json`, as messages name it.
    pub fn name(self) -> &'static str {
        match self {
            TextFormat::Toml => "toml",
            TextFormat::Json => "json",
        }
    }

    /// JSON for a path ending in `.json` (any case), TOML otherwise.
    pub fn of_path(path: &Path) -> Self {
        match path.extension() {
            Some(e) if e.eq_ignore_ascii_case("json") => TextFormat::Json,
            _ => TextFormat::Toml,
        }
    }
}

/// Most `base` files in a chain (a file over a file over …): more is a mistake.
pub const MAX_BASE_DEPTH: usize = 8;

/// The top-level key that names a text's base file.
pub const BASE_KEY: &str = "base";

/// A message of a scenario text that cannot be used, as [`Error::Parse`].
fn parse_error(format: &'static str, message: String) -> Error {
    Error::Parse {
        format,
        message: echo_within(&message, MAX_MESSAGE_CHARS),
    }
}

/// The dotted path (`obstacles.0.top`) of a `serde_path_to_error` path; empty at the root.
fn dotted(path: &serde_path_to_error::Path) -> String {
    use serde_path_to_error::Segment;
    let parts: Vec<String> = path
        .iter()
        .filter_map(|s| match s {
            Segment::Seq { index } => Some(index.to_string()),
            Segment::Map { key } | Segment::Enum { variant: key } => Some(echo(key)),
            Segment::Unknown => None,
        })
        .collect();
    parts.join(".")
}

/// Line and column (1-based) of byte `offset` of `text`.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let head = &text.as_bytes()[..offset.min(text.len())];
    let line = head.iter().filter(|&&b| b == b'\n').count() + 1;
    let start = head.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    let column = String::from_utf8_lossy(&head[start..]).chars().count() + 1;
    (line, column)
}

/// The first TOML datetime in `v` (no scenario field holds one), with its dotted path.
fn find_datetime(prefix: &str, v: &toml::Value) -> Option<(String, String)> {
    let join = |k: &str| {
        if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}.{k}")
        }
    };
    match v {
        toml::Value::Datetime(d) => Some((prefix.to_string(), d.to_string())),
        toml::Value::Table(t) => t.iter().find_map(|(k, x)| find_datetime(&join(k), x)),
        toml::Value::Array(a) => a
            .iter()
            .enumerate()
            .find_map(|(i, x)| find_datetime(&join(&i.to_string()), x)),
        _ => None,
    }
}

/// The message of a TOML syntax error; a repeated key is named as written (the parser
/// says only "duplicate key" and points at it).
fn toml_message(text: &str, e: &toml::de::Error) -> String {
    let m = e.message().trim();
    let key = e
        .span()
        .and_then(|span| text.get(span))
        .map(str::trim)
        .filter(|k| !k.is_empty() && !k.contains('\n'));
    match key {
        Some(k) if m == "duplicate key" => {
            format!("duplicate key `{}`: a key may be given once", echo(k))
        }
        _ => m.to_string(),
    }
}

/// Refuses a scenario text over [`MAX_SCENARIO_BYTES`].
fn check_size(format: &'static str, len: usize) -> Result<()> {
    if len > MAX_SCENARIO_BYTES {
        return Err(parse_error(
            format,
            format!(
                "the text has {len} bytes, more than the {MAX_SCENARIO_BYTES} a scenario may have"
            ),
        ));
    }
    Ok(())
}

/// What a text writes: its tables and keys (values ignored, but a string kept for
/// `base`). Read with `deserialize_any`, so every value a typed field accepts (a TOML
/// integer past i64, which `toml::Value` refuses) is accepted here too.
enum Shape {
    Table(std::collections::BTreeMap<String, Shape>),
    Text(String),
    Other,
}

impl<'de> serde::Deserialize<'de> for Shape {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        use serde::de::{IgnoredAny, MapAccess, SeqAccess, Visitor};
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Shape;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a scenario value")
            }
            fn visit_bool<E>(self, _: bool) -> std::result::Result<Shape, E> {
                Ok(Shape::Other)
            }
            fn visit_i64<E>(self, _: i64) -> std::result::Result<Shape, E> {
                Ok(Shape::Other)
            }
            fn visit_u64<E>(self, _: u64) -> std::result::Result<Shape, E> {
                Ok(Shape::Other)
            }
            fn visit_i128<E>(self, _: i128) -> std::result::Result<Shape, E> {
                Ok(Shape::Other)
            }
            fn visit_u128<E>(self, _: u128) -> std::result::Result<Shape, E> {
                Ok(Shape::Other)
            }
            fn visit_f64<E>(self, _: f64) -> std::result::Result<Shape, E> {
                Ok(Shape::Other)
            }
            fn visit_str<E>(self, s: &str) -> std::result::Result<Shape, E> {
                Ok(Shape::Text(s.to_string()))
            }
            fn visit_unit<E>(self) -> std::result::Result<Shape, E> {
                Ok(Shape::Other)
            }
            fn visit_seq<A: SeqAccess<'de>>(
                self,
                mut a: A,
            ) -> std::result::Result<Shape, A::Error> {
                while a.next_element::<IgnoredAny>()?.is_some() {}
                Ok(Shape::Other)
            }
            fn visit_map<A: MapAccess<'de>>(
                self,
                mut a: A,
            ) -> std::result::Result<Shape, A::Error> {
                let mut out = std::collections::BTreeMap::new();
                while let Some(k) = a.next_key::<String>()? {
                    let v = a.next_value::<Shape>()?;
                    out.insert(k, v);
                }
                Ok(Shape::Table(out))
            }
        }
        d.deserialize_any(V)
    }
}

impl Shape {
    /// The dotted paths of every key the text writes, tables included (`task`,
    /// `obstacles`, `crane.trolley_mass`).
    fn written(&self) -> BTreeSet<String> {
        fn walk(prefix: &str, s: &Shape, out: &mut BTreeSet<String>) {
            if let Shape::Table(t) = s {
                for (k, x) in t {
                    let p = join(prefix, k);
                    out.insert(p.clone());
                    walk(&p, x, out);
                }
            }
        }
        let mut out = BTreeSet::new();
        walk("", self, &mut out);
        out.remove(BASE_KEY);
        out
    }

    /// The file the top-level `base` names, if any.
    fn base(&self, format: &'static str) -> Result<Option<String>> {
        let Shape::Table(t) = self else {
            return Ok(None);
        };
        match t.get(BASE_KEY) {
            None => Ok(None),
            Some(Shape::Text(b)) => Ok(Some(b.clone())),
            Some(Shape::Table(_)) => Err(base_not_text(format, "a table")),
            Some(Shape::Other) => Err(base_not_text(format, "a value that is not a string")),
        }
    }
}

fn join(prefix: &str, k: &str) -> String {
    if prefix.is_empty() {
        k.to_string()
    } else {
        format!("{prefix}.{k}")
    }
}

/// A parsed scenario text: what it writes, its own scenario over the paper's, and the
/// base file it names.
struct Parsed {
    written: BTreeSet<String>,
    own: Scenario,
    base: Option<String>,
}

/// Parses `text`: syntax, then the fields it writes over the paper's scenario (errors
/// name the dotted path; TOML also the line and column when the text names no base).
fn parse(text: &str, format: TextFormat) -> Result<Parsed> {
    let f = format.name();
    check_size(f, text.len())?;
    if text.trim().is_empty() {
        // An empty file (TOML or JSON): nothing differs from the paper's scenario.
        return Ok(Parsed {
            written: BTreeSet::new(),
            own: Scenario::paper(),
            base: None,
        });
    }
    let typed = |e: serde_path_to_error::Error<String>| {
        let (m, path) = (e.inner().clone(), dotted(e.path()));
        let msg = hinted(&path, &m);
        field_error(f, &path, msg)
    };
    match format {
        TextFormat::Toml => {
            let at = |e: &toml::de::Error| match e.span() {
                Some(span) => {
                    let (l, c) = line_column(text, span.start);
                    format!(" (line {l}, column {c})")
                }
                None => String::new(),
            };
            let de = toml::Deserializer::parse(text)
                .map_err(|e| parse_error(f, format!("{}{}", toml_message(text, &e), at(&e))))?;
            // A datetime deserializes as a private map; name it for what it is.
            if let Ok(v) = toml::from_str::<toml::Value>(text) {
                if let Some((path, d)) = find_datetime("", &v) {
                    return Err(parse_error(
                        f,
                        format!(
                            "`{path}`: a TOML datetime ({d}) is not a value of any scenario field"
                        ),
                    ));
                }
            }
            let shape: Shape = toml::from_str(text)
                .map_err(|e| parse_error(f, format!("{}{}", toml_message(text, &e), at(&e))))?;
            let base = shape.base(f)?;
            let own = if base.is_none() {
                // The text itself, so that errors carry line and column.
                serde_path_to_error::deserialize(de).map_err(|e| {
                    let (inner, path) = (e.inner(), dotted(e.path()));
                    let m = inner.message().trim();
                    let msg = format!("{}{}", hinted(&path, m), at(inner));
                    field_error(f, &path, msg)
                })?
            } else {
                let mut v: toml::Value = toml::from_str(text)
                    .map_err(|e| parse_error(f, format!("{}{}", toml_message(text, &e), at(&e))))?;
                if let Some(t) = v.as_table_mut() {
                    t.remove(BASE_KEY);
                }
                serde_path_to_error::deserialize(v).map_err(|e| {
                    let path = e.path().clone();
                    typed(serde_path_to_error::Error::new(
                        path,
                        e.into_inner().message().trim().to_string(),
                    ))
                })?
            };
            Ok(finish(&shape, own, base))
        }
        TextFormat::Json => {
            let Strict(mut v) =
                serde_json::from_str(text).map_err(|e| parse_error(f, e.to_string()))?;
            let shape: Shape =
                serde_json::from_str(text).map_err(|e| parse_error(f, e.to_string()))?;
            let base = shape.base(f)?;
            if let Some(m) = v.as_object_mut() {
                m.remove(BASE_KEY);
            }
            let own = serde_path_to_error::deserialize(v).map_err(|e| {
                let path = e.path().clone();
                typed(serde_path_to_error::Error::new(
                    path,
                    e.into_inner().to_string(),
                ))
            })?;
            Ok(finish(&shape, own, base))
        }
    }
}

/// A JSON value whose objects repeat no key (`serde_json::Value` keeps the last one
/// silently; a scenario's fields are refused when given twice).
struct Strict(serde_json::Value);

/// Why [`strict_json`] refused a text.
pub(crate) enum StrictJsonError {
    /// The text is not JSON (the parser's message).
    Syntax(String),
    /// An object repeats a key: the object's dotted path (none at the root), the key,
    /// line and column.
    Repeated(String),
}

/// Reads a JSON text whose objects repeat no key (plan files; a scenario's own JSON is
/// read by [`Strict`] in [`parse`]).
pub(crate) fn strict_json(text: &str) -> std::result::Result<serde_json::Value, StrictJsonError> {
    let mut de = serde_json::Deserializer::from_str(text);
    let value = serde_path_to_error::deserialize(&mut de)
        .map(|Strict(v)| v)
        .map_err(|e| {
            let path = dotted(e.path());
            let inner = e.into_inner();
            if inner.is_data() {
                let at = if path.is_empty() {
                    String::new()
                } else {
                    format!("`{path}`: ")
                };
                StrictJsonError::Repeated(format!("{at}{inner}"))
            } else {
                StrictJsonError::Syntax(inner.to_string())
            }
        })?;
    de.end()
        .map_err(|e| StrictJsonError::Syntax(e.to_string()))?;
    Ok(value)
}

impl<'de> serde::Deserialize<'de> for Strict {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        use serde::de::{Error as _, MapAccess, SeqAccess, Visitor};
        use serde_json::Value;
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Strict;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a JSON value")
            }
            fn visit_bool<E>(self, b: bool) -> std::result::Result<Strict, E> {
                Ok(Strict(Value::Bool(b)))
            }
            fn visit_i64<E>(self, i: i64) -> std::result::Result<Strict, E> {
                Ok(Strict(Value::from(i)))
            }
            fn visit_u64<E>(self, u: u64) -> std::result::Result<Strict, E> {
                Ok(Strict(Value::from(u)))
            }
            fn visit_f64<E>(self, x: f64) -> std::result::Result<Strict, E> {
                Ok(Strict(
                    serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number),
                ))
            }
            fn visit_str<E>(self, s: &str) -> std::result::Result<Strict, E> {
                Ok(Strict(Value::String(s.to_string())))
            }
            fn visit_unit<E>(self) -> std::result::Result<Strict, E> {
                Ok(Strict(Value::Null))
            }
            fn visit_seq<A: SeqAccess<'de>>(
                self,
                mut a: A,
            ) -> std::result::Result<Strict, A::Error> {
                let mut out = Vec::new();
                while let Some(Strict(x)) = a.next_element()? {
                    out.push(x);
                }
                Ok(Strict(Value::Array(out)))
            }
            fn visit_map<A: MapAccess<'de>>(
                self,
                mut a: A,
            ) -> std::result::Result<Strict, A::Error> {
                let mut out = serde_json::Map::new();
                while let Some(k) = a.next_key::<String>()? {
                    let Strict(x) = a.next_value()?;
                    if out.insert(k.clone(), x).is_some() {
                        return Err(A::Error::custom(format!("duplicate field `{}`", echo(&k))));
                    }
                }
                Ok(Strict(Value::Object(out)))
            }
        }
        d.deserialize_any(V)
    }
}

/// `message`, and for an unknown key the nearest field path right after the key
/// ("unknown field `x`; did you mean `crane.y`?, expected one of …"), so that the cap on
/// a message's length cuts the list, not the hint.
fn hinted(path: &str, message: &str) -> String {
    if !message.starts_with("unknown field") || path.is_empty() {
        return message.to_string();
    }
    let hint = Scenario::paper().did_you_mean(path);
    match message.split_once(", expected") {
        Some((head, rest)) => format!("{head}{hint}, expected{rest}"),
        None => format!("{message}{hint}"),
    }
}

/// A parse error at a dotted path (none at the root).
fn field_error(format: &'static str, path: &str, message: String) -> Error {
    if path.is_empty() {
        parse_error(format, message)
    } else {
        parse_error(format, format!("`{path}`: {message}"))
    }
}

fn base_not_text(format: &'static str, found: &str) -> Error {
    parse_error(
        format,
        format!("`{BASE_KEY}`: expected the path of a scenario file (a string), found {found}"),
    )
}

/// The wall rule ([merge rules](crate::scenario::io)) on the text's own scenario.
fn finish(shape: &Shape, mut own: Scenario, base: Option<String>) -> Parsed {
    let written = shape.written();
    if !written.contains("task") && written.contains("obstacles") {
        own.task.obstacle_position = None;
        own.task.obstacle_top = None;
    }
    Parsed { written, own, base }
}

impl Parsed {
    /// The text over a base file's scenario: the fields it writes from its own scenario,
    /// the rest (the wall too) from `base`.
    fn over(&self, base: &Scenario) -> Scenario {
        let mut s = base.clone();
        // The optional `[planner.robust]`: written, it is the text's (created with its
        // defaults over a base without it, then its fields copied as any field's);
        // written as JSON `null`, it is unset.
        if self.written.contains("planner.robust") {
            match &self.own.planner.robust {
                None => s.planner.robust = None,
                Some(_) if s.planner.robust.is_none() => {
                    s.planner.robust = Some(Default::default());
                }
                Some(_) => {}
            }
        }
        for f in FIELDS.iter().filter(|f| self.written.contains(f.path)) {
            (f.copy)(&self.own, &mut s);
        }
        if self.written.contains("obstacles") {
            s.obstacles = self.own.obstacles.clone();
        }
        s
    }
}

/// Reads a base file for [`Scenario::from_text_over_files`]: the path as the text names
/// it, resolved against the directory of the text that names it.
pub trait BaseReader {
    /// The file's identity (e.g. its canonical path: two names of one file are one
    /// identity, so a cycle through a link is found) and its text, or why it cannot be
    /// read (one line).
    fn read(&mut self, path: &Path) -> std::result::Result<(PathBuf, String), String>;
}

impl<F: FnMut(&Path) -> std::result::Result<(PathBuf, String), String>> BaseReader for F {
    fn read(&mut self, path: &Path) -> std::result::Result<(PathBuf, String), String> {
        self(path)
    }
}

impl Scenario {
    /// Parses a TOML scenario over the paper's ([merge rules](crate::scenario::io)); unknown keys are
    /// errors. Does not validate. Errors name the dotted field path and the line and
    /// column; texts over [`MAX_SCENARIO_BYTES`] are refused. A text that names a `base`
    /// file is refused: read it with [`Scenario::from_text_over_files`].
    pub fn from_toml_str(text: &str) -> Result<Self> {
        Self::from_text(text, TextFormat::Toml)
    }

    /// Parses a JSON scenario over the paper's, as [`Scenario::from_toml_str`] (errors
    /// name the dotted field path).
    pub fn from_json_str(text: &str) -> Result<Self> {
        Self::from_text(text, TextFormat::Json)
    }

    /// Parses a scenario text of `format` over the paper's (no `base` file).
    pub fn from_text(text: &str, format: TextFormat) -> Result<Self> {
        let p = parse(text, format)?;
        if let Some(b) = &p.base {
            return Err(parse_error(
                format.name(),
                format!(
                    "`{BASE_KEY} = \"{}\"`: a base file is read by the CLI and Python (`Scenario::from_text_over_files` in Rust)",
                    echo(b)
                ),
            ));
        }
        Ok(p.own)
    }

    /// Parses a scenario text of `format` over the paper's, or over its `base` file
    /// (itself over its own base, at most [`MAX_BASE_DEPTH`] deep). `dir` is the directory
    /// a relative `base` path is resolved against (the text's own file's directory);
    /// `origin` names the text in messages and, with its identity, in cycles.
    pub fn from_text_over_files(
        text: &str,
        format: TextFormat,
        dir: &Path,
        origin: Option<PathBuf>,
        reader: &mut dyn BaseReader,
    ) -> Result<Self> {
        let mut chain: Vec<PathBuf> = origin.into_iter().collect();
        over_files(text, format, dir, &mut chain, reader)
    }
}

fn over_files(
    text: &str,
    format: TextFormat,
    dir: &Path,
    chain: &mut Vec<PathBuf>,
    reader: &mut dyn BaseReader,
) -> Result<Scenario> {
    let p = parse(text, format)?;
    let Some(b) = &p.base else {
        return Ok(p.own);
    };
    let f = format.name();
    let named = format!("`{BASE_KEY} = \"{}\"`", echo(b));
    if chain.len() > MAX_BASE_DEPTH {
        return Err(parse_error(
            f,
            format!("{named}: more than {MAX_BASE_DEPTH} base files in a chain"),
        ));
    }
    let path = dir.join(b);
    let (identity, base_text) = reader
        .read(&path)
        .map_err(|e| parse_error(f, format!("{named}: {e}")))?;
    if let Some(i) = chain.iter().position(|c| *c == identity) {
        let cycle: Vec<String> = chain[i..]
            .iter()
            .chain([&identity])
            .map(|c| echo(&c.display().to_string()))
            .collect();
        return Err(parse_error(
            f,
            format!(
                "{named}: the base files form a cycle ({})",
                cycle.join(" -> ")
            ),
        ));
    }
    chain.push(identity);
    let base_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let base = over_files(
        &base_text,
        TextFormat::of_path(&path),
        &base_dir,
        chain,
        reader,
    )
    .map_err(|e| match e {
        // Named once, by the innermost file the error is in.
        Error::Parse { format, message } if !message.starts_with("in base file ") => {
            let file = echo(&path.display().to_string());
            parse_error(format, format!("in base file {file}: {message}"))
        }
        other => other,
    })?;
    Ok(p.over(&base))
}
