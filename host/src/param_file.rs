//! Parameter files: one controller parameter set as a commented TOML file.
//!
//! Every command that takes or produces a parameter set reads and writes this
//! format (`gaitlab params --format toml`, trials, the learner's `best.toml`,
//! robot upload and download):
//!
//! ```toml
//! # gaitlab parameter set: walk controller, schema 0x0123456789abcdef
//! # Each value must stay inside its bounds; `gaitlab params walk` lists them.
//! behaviour = "walk"
//!
//! # Amplitude A of the torso oscillator [rad] in [0.02, 0.35], step 0.01
//! amplitude = 0.1
//! ```
//!
//! with one commented key per parameter, in schema order. When reading, the
//! order of the keys and the comments do not matter (the schema hash in the
//! first comment is informational only), integers count as numbers, and every
//! value must be finite and inside its bounds: out-of-bounds values are
//! refused, never clamped. Each error names the file, the line and the
//! parameter, and says what is allowed.
//!
//! Values are `f32`. Writing picks the shortest decimal that reads back (as
//! TOML's `f64`, then rounded to `f32`) to exactly the same bits, so that a
//! write followed by a read is bit-exact.

use std::ffi::OsString;
use std::fmt::Write as _;
use std::fs;
use std::io::{self, Write as _};
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

use fuzzy_nostd::{Behaviour, ParamSpec, Schema};
use toml::Spanned;
use toml::de::{DeTable, DeValue};

use crate::HostError;

/// The key that names the behaviour.
const BEHAVIOUR_KEY: &str = "behaviour";

/// One behaviour's parameter set, validated against its schema.
///
/// The fields are private so that a `ParamFile` always holds exactly one
/// in-bounds, finite value per schema parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamFile {
    behaviour: Behaviour,
    values: Vec<f32>,
}

impl ParamFile {
    /// The behaviour's default (hand-made) parameter set.
    pub fn defaults(behaviour: Behaviour) -> ParamFile {
        let values = behaviour
            .schema()
            .params
            .iter()
            .map(|p| p.default)
            .collect();
        ParamFile { behaviour, values }
    }

    /// A parameter set from values in schema order, validated against the
    /// behaviour's schema (count, finiteness, bounds).
    pub fn new(behaviour: Behaviour, values: Vec<f32>) -> Result<ParamFile, HostError> {
        behaviour
            .schema()
            .validate(&values)
            .map_err(|source| HostError::InvalidParameters { behaviour, source })?;
        Ok(ParamFile { behaviour, values })
    }

    /// The behaviour the parameters are for.
    pub fn behaviour(&self) -> Behaviour {
        self.behaviour
    }

    /// The behaviour's schema.
    pub fn schema(&self) -> Schema {
        self.behaviour.schema()
    }

    /// The values, in schema order.
    pub fn values(&self) -> &[f32] {
        &self.values
    }

    /// The values, in schema order, by value.
    pub fn into_values(self) -> Vec<f32> {
        self.values
    }

    /// The value of the parameter called `name`, if the schema has one.
    pub fn get(&self, name: &str) -> Option<f32> {
        let (index, _) = self.schema().find(name)?;
        self.values.get(index).copied()
    }

    /// The parameter file's text: a header, the behaviour, then one commented
    /// key per parameter in schema order.
    pub fn to_toml(&self) -> String {
        let schema = self.schema();
        let name = self.behaviour.name();
        let mut text = String::new();
        // Writing into a String cannot fail.
        let _ = writeln!(
            text,
            "# gaitlab parameter set: {name} controller, schema {:#018x}",
            schema.hash()
        );
        let _ = writeln!(
            text,
            "# Each value must stay inside its bounds; `gaitlab params {name}` lists them."
        );
        let _ = writeln!(text, "{BEHAVIOUR_KEY} = \"{name}\"");
        for (spec, &value) in schema.params.iter().zip(&self.values) {
            let _ = writeln!(text);
            let _ = writeln!(
                text,
                "# {} [{}] in [{}, {}], step {}",
                // The schema's docs come from doc comments and keep their
                // leading space.
                spec.doc.trim(),
                spec.unit,
                spec.min,
                spec.max,
                spec.step
            );
            let _ = writeln!(text, "{} = {}", spec.name, format_value(value));
        }
        text
    }

    /// Parses a parameter file for whichever behaviour it names. `source`
    /// names the text in error messages (usually the file name).
    pub fn parse(text: &str, source: &str) -> Result<ParamFile, HostError> {
        parse(text, source, None)
    }

    /// Parses a parameter file that must be for `expected`: a file for another
    /// behaviour is refused with [`HostError::WrongBehaviour`] before any of
    /// its parameters are looked at.
    pub fn parse_as(expected: Behaviour, text: &str, source: &str) -> Result<ParamFile, HostError> {
        parse(text, source, Some(expected))
    }

    /// Reads and parses the parameter file at `path`.
    pub fn read(path: &Path) -> Result<ParamFile, HostError> {
        let text = read_text(path)?;
        ParamFile::parse(&text, &path.display().to_string())
    }

    /// Reads and parses the parameter file at `path`, which must be for
    /// `expected` (see [`ParamFile::parse_as`]).
    pub fn read_as(expected: Behaviour, path: &Path) -> Result<ParamFile, HostError> {
        let text = read_text(path)?;
        ParamFile::parse_as(expected, &text, &path.display().to_string())
    }

    /// Writes the parameter file to `path`, atomically: the text goes to a
    /// temporary file in the same directory, which is then renamed over
    /// `path`, so a reader never sees a half-written file.
    pub fn write(&self, path: &Path) -> Result<(), HostError> {
        write_atomic(path, self.to_toml().as_bytes()).map_err(|source| HostError::Io {
            action: "write parameter file",
            path: path.to_owned(),
            source,
        })
    }
}

fn read_text(path: &Path) -> Result<String, HostError> {
    fs::read_to_string(path).map_err(|source| HostError::Io {
        action: "read parameter file",
        path: path.to_owned(),
        source,
    })
}

fn parse(text: &str, file: &str, expected: Option<Behaviour>) -> Result<ParamFile, HostError> {
    let table = DeTable::parse(text).map_err(|error| {
        let position = error.span().map(|span| Position::of(text, span.start));
        HostError::TomlSyntax {
            file: file.to_owned(),
            line: position.map(|p| p.line),
            column: position.map(|p| p.column),
            message: error.message().to_owned(),
        }
    })?;
    let table = table.get_ref();
    let line_of = |offset: usize| Position::of(text, offset).line;

    let (behaviour, behaviour_line) = parse_behaviour(table, file, &line_of)?;
    if let Some(expected) = expected
        && expected != behaviour
    {
        return Err(HostError::WrongBehaviour {
            file: file.to_owned(),
            line: behaviour_line,
            expected,
            found: behaviour,
        });
    }
    let schema = behaviour.schema();

    // Report problems in the order they appear in the file.
    let mut entries: Vec<(&Spanned<_>, &Spanned<DeValue<'_>>)> = table
        .iter()
        .filter(|(key, _)| key.get_ref() != BEHAVIOUR_KEY)
        .collect();
    entries.sort_by_key(|(key, _)| key.span().start);

    let mut values: Vec<Option<f32>> = vec![None; schema.len()];
    for (key, value) in entries {
        let name: &str = key.get_ref();
        let Some((index, spec)) = schema.find(name) else {
            return Err(HostError::UnknownParameter {
                file: file.to_owned(),
                line: line_of(key.span().start),
                behaviour,
                name: name.to_owned(),
                suggestion: nearest_name(&schema, name),
            });
        };
        let line = line_of(value.span().start);
        let raw = text.get(value.span()).unwrap_or("?");
        values[index] = Some(parse_value(spec, value.get_ref(), raw, file, line)?);
    }

    let values = schema
        .params
        .iter()
        .zip(values)
        .map(|(spec, value)| {
            value.ok_or_else(|| HostError::MissingParameter {
                file: file.to_owned(),
                behaviour,
                name: spec.name,
                min: spec.min,
                max: spec.max,
            })
        })
        .collect::<Result<Vec<f32>, HostError>>()?;
    Ok(ParamFile { behaviour, values })
}

/// The behaviour named by the file and the line of its value.
fn parse_behaviour(
    table: &DeTable<'_>,
    file: &str,
    line_of: &dyn Fn(usize) -> usize,
) -> Result<(Behaviour, usize), HostError> {
    let Some(value) = table.get(BEHAVIOUR_KEY) else {
        return Err(HostError::MissingBehaviour {
            file: file.to_owned(),
        });
    };
    let line = line_of(value.span().start);
    let found = match value.get_ref() {
        DeValue::String(name) => match Behaviour::from_name(name) {
            Some(behaviour) => return Ok((behaviour, line)),
            None => format!("{:?}", name.as_ref()),
        },
        other => with_article(other.type_str()).to_owned(),
    };
    Err(HostError::UnknownBehaviour {
        file: file.to_owned(),
        line,
        found,
    })
}

/// One parameter's value, converted to `f32` and checked against its spec.
fn parse_value(
    spec: &'static ParamSpec,
    value: &DeValue<'_>,
    raw: &str,
    file: &str,
    line: usize,
) -> Result<f32, HostError> {
    let not_a_number = |found| HostError::NotANumber {
        file: file.to_owned(),
        line,
        name: spec.name,
        found,
        min: spec.min,
        max: spec.max,
    };
    let number: f64 = match value {
        DeValue::Float(float) => float.as_str().parse().ok(),
        DeValue::Integer(integer) if integer.radix() == 10 => integer.as_str().parse().ok(),
        // TOML integers are 64-bit; i128 holds every one of them.
        DeValue::Integer(integer) => i128::from_str_radix(integer.as_str(), integer.radix())
            .ok()
            .map(|i| i as f64),
        other => return Err(not_a_number(with_article(other.type_str()))),
    }
    .ok_or_else(|| not_a_number("a number that cannot be read"))?;

    if !number.is_finite() {
        return Err(HostError::NotFinite {
            file: file.to_owned(),
            line,
            name: spec.name,
            found: raw.to_owned(),
            min: spec.min,
            max: spec.max,
        });
    }
    // Bounds are f32 and are checked on the f32 value: `0.35` in a file is the
    // f32 bound 0.35 exactly, although the two differ as f64.
    let value = number as f32;
    if spec.check(value).is_err() {
        // Finite as f64 but not as f32, or outside the bounds.
        return Err(HostError::OutOfBounds {
            file: file.to_owned(),
            line,
            name: spec.name,
            found: raw.to_owned(),
            value: number,
            min: spec.min,
            max: spec.max,
        });
    }
    Ok(value)
}

/// A TOML type name with its article, as in "found a string".
fn with_article(type_str: &'static str) -> &'static str {
    match type_str {
        "string" => "a string",
        "integer" => "an integer",
        "float" => "a float",
        "boolean" => "a boolean",
        "datetime" => "a datetime",
        "array" => "an array",
        "table" => "a table",
        _ => "a value of another type",
    }
}

/// The schema name nearest to `name` in edit distance, if it is close enough
/// to be a likely typo.
fn nearest_name(schema: &Schema, name: &str) -> Option<&'static str> {
    let threshold = (name.chars().count() / 3).max(2);
    schema
        .params
        .iter()
        .map(|spec| (edit_distance(name, spec.name), spec.name))
        .filter(|&(distance, _)| distance <= threshold)
        .min_by_key(|&(distance, _)| distance)
        .map(|(_, nearest)| nearest)
}

/// Levenshtein distance in characters.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut previous: Vec<usize> = (0..=b.len()).collect();
    let mut current = vec![0; b.len() + 1];
    for (i, ca) in a.chars().enumerate() {
        current[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let substitution = previous[j] + usize::from(ca != cb);
            current[j + 1] = substitution.min(previous[j + 1] + 1).min(current[j] + 1);
        }
        std::mem::swap(&mut previous, &mut current);
    }
    previous[b.len()]
}

/// A 1-based line and column (in characters) in a text.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Position {
    line: usize,
    column: usize,
}

impl Position {
    /// The position of the byte `offset` of `text` (clamped to its length).
    fn of(text: &str, offset: usize) -> Position {
        let before = &text.as_bytes()[..offset.min(text.len())];
        let line_start = before
            .iter()
            .rposition(|&b| b == b'\n')
            .map_or(0, |i| i + 1);
        Position {
            line: before.iter().filter(|&&b| b == b'\n').count() + 1,
            column: String::from_utf8_lossy(&before[line_start..])
                .chars()
                .count()
                + 1,
        }
    }
}

/// `value` as a TOML float that reads back (as `f64`, then `as f32`) to the
/// same bits: the shortest `f32` decimal when that works, else more digits.
fn format_value(value: f32) -> String {
    for candidate in [
        format!("{value}"),
        format!("{value:e}"),
        format!("{value:.9e}"),
    ] {
        let candidate = as_toml_float(candidate);
        if reads_back(&candidate, value) {
            return candidate;
        }
    }
    // The f32 widened to f64 is exact, and the shortest f64 decimal reads
    // back to that f64 exactly, so this always round-trips.
    as_toml_float(format!("{:?}", f64::from(value)))
}

/// Makes an integer-looking decimal (`6`) a TOML float (`6.0`).
fn as_toml_float(mut text: String) -> String {
    if !text.contains(['.', 'e', 'E']) {
        text.push_str(".0");
    }
    text
}

/// Whether `text`, read the way a parameter file is read, gives `value`'s bits.
fn reads_back(text: &str, value: f32) -> bool {
    text.parse::<f64>()
        .is_ok_and(|read| (read as f32).to_bits() == value.to_bits())
}

/// Writes `bytes` to a temporary file next to `path`, then renames it over
/// `path`; the temporary file is removed if anything fails.
fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let file_name = path.file_name().ok_or_else(|| {
        io::Error::new(io::ErrorKind::InvalidInput, "the path does not name a file")
    })?;
    let directory = match path.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => parent,
        _ => Path::new("."),
    };
    let mut temporary = OsString::from(".");
    temporary.push(file_name);
    temporary.push(format!(
        ".{}-{}.tmp",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let temporary = directory.join(temporary);

    let result = (|| {
        let mut file = fs::File::create(&temporary)?;
        file.write_all(bytes)?;
        file.sync_all()?;
        drop(file);
        fs::rename(&temporary, path)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&temporary);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positions_are_one_based_lines_and_columns() {
        let text = "a = 1\nbé = 2\n";
        assert_eq!(Position::of(text, 0), Position { line: 1, column: 1 });
        assert_eq!(Position::of(text, 6), Position { line: 2, column: 1 });
        // `é` is two bytes but one column.
        assert_eq!(Position::of(text, 9), Position { line: 2, column: 3 });
        assert_eq!(Position::of(text, 1000).line, 3);
    }

    #[test]
    fn edit_distance_counts_single_character_edits() {
        assert_eq!(edit_distance("amplitude", "amplitude"), 0);
        assert_eq!(edit_distance("amplitud", "amplitude"), 1);
        assert_eq!(edit_distance("gian", "gain"), 2);
        assert_eq!(edit_distance("", "abc"), 3);
    }

    #[test]
    fn nearest_name_suggests_typos_only() {
        let schema = Behaviour::Walk.schema();
        assert_eq!(nearest_name(&schema, "amplitud"), Some("amplitude"));
        assert_eq!(nearest_name(&schema, "swing_hp"), Some("swing_hip"));
        assert_eq!(nearest_name(&schema, "wobble_factor"), None);
    }

    #[test]
    fn format_value_writes_floats() {
        assert_eq!(format_value(6.0), "6.0");
        assert_eq!(format_value(0.1), "0.1");
        assert_eq!(format_value(-0.0), "-0.0");
        assert_eq!(format_value(-0.04), "-0.04");
    }

    /// Some f32 values' shortest decimal does not survive the detour through
    /// f64 (double rounding); `format_value` must notice and use more digits.
    #[test]
    fn format_value_falls_back_when_the_shortest_decimal_does_not_read_back() {
        let tricky = f32::from_bits(FALLBACK_BITS);
        let shortest = format!("{tricky}");
        assert!(!reads_back(&shortest, tricky), "{shortest} reads back");
        for value in [tricky, -tricky] {
            let written = format_value(value);
            assert_eq!(written.trim_start_matches('-'), "7.038530692e-26");
            assert!(reads_back(&written, value), "{written} does not read back");
            let file = format!("behaviour = \"walk\"\nx = {written}\n");
            assert!(
                toml::from_str::<toml::Table>(&file).is_ok(),
                "{written} is not TOML"
            );
        }
    }

    /// An f32 whose shortest `{}` decimal, parsed as f64 and rounded to f32,
    /// gives another f32: 7.038531e-26, the only positive one (a search of
    /// every positive finite f32 found no other).
    const FALLBACK_BITS: u32 = 0x15ae_43fd;
}
