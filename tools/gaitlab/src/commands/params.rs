//! `gaitlab params <walk|kick> [--format table|toml] [--output FILE]`.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::ValueEnum;
use fuzzy_nostd::Behaviour;
use gaitlab_host::ParamFile;

use crate::{args, output};

/// Arguments of `gaitlab params`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The controller: walk or kick.
    #[arg(value_parser = args::behaviour())]
    pub behaviour: Behaviour,
    /// What to print: a readable table of the schema, or the default
    /// parameter file. [default: table, or toml with --output]
    #[arg(long, value_enum)]
    pub format: Option<Format>,
    /// Write to FILE instead of standard output.
    #[arg(long, short, value_name = "FILE")]
    pub output: Option<PathBuf>,
}

/// The output formats of `gaitlab params`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// One aligned row per parameter: name, unit, min, max, default, step, doc.
    Table,
    /// The default parameter file (TOML), ready to edit and pass to other commands.
    Toml,
}

/// Runs `gaitlab params`.
pub fn run(args: &Args) -> Result<()> {
    // Written to a file, the parameter file is what one wants; a table in a
    // `.toml` file would only fail to parse later.
    let format = args.format.unwrap_or(match args.output {
        Some(_) => Format::Toml,
        None => Format::Table,
    });
    match (format, &args.output) {
        (Format::Toml, Some(path)) => {
            ParamFile::defaults(args.behaviour).write(path)?;
            eprintln!(
                "wrote the default {} parameters to {}",
                args.behaviour.name(),
                path.display()
            );
        }
        (Format::Toml, None) => {
            output::stdout(&ParamFile::defaults(args.behaviour).to_toml())
                .context("cannot write to standard output")?;
        }
        (Format::Table, Some(path)) => std::fs::write(path, table(args.behaviour))
            .with_context(|| format!("cannot write `{}`", path.display()))?,
        (Format::Table, None) => {
            output::stdout(&table(args.behaviour)).context("cannot write to standard output")?;
        }
    }
    Ok(())
}

/// The schema of `behaviour` as a header line and an aligned table.
fn table(behaviour: Behaviour) -> String {
    let schema = behaviour.schema();
    let header = ["name", "unit", "min", "max", "default", "step", "doc"];
    let rows: Vec<[String; 7]> = schema
        .params
        .iter()
        .map(|p| {
            [
                p.name.to_owned(),
                p.unit.to_owned(),
                p.min.to_string(),
                p.max.to_string(),
                p.default.to_string(),
                p.step.to_string(),
                p.doc.trim().to_owned(),
            ]
        })
        .collect();
    let mut widths = header.map(str::len);
    for row in &rows {
        for (width, cell) in widths.iter_mut().zip(row) {
            *width = (*width).max(cell.chars().count());
        }
    }

    let mut text = String::new();
    // Writing into a String cannot fail.
    let _ = writeln!(
        text,
        "{} controller: {} parameters, schema {:#018x}\n",
        behaviour.name(),
        schema.len(),
        schema.hash()
    );
    let header = header.map(str::to_owned);
    for row in std::iter::once(&header).chain(&rows) {
        let mut line = String::new();
        for (column, (cell, width)) in row.iter().zip(widths).enumerate() {
            match column {
                // name, unit: left-aligned; the doc is last and not padded.
                0 | 1 => {
                    let _ = write!(line, "{cell:<width$}  ");
                }
                6 => line.push_str(cell),
                // numbers: right-aligned
                _ => {
                    let _ = write!(line, "{cell:>width$}  ");
                }
            }
        }
        text.push_str(line.trim_end());
        text.push('\n');
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_columns_line_up() {
        let text = table(Behaviour::Kick);
        let lines: Vec<&str> = text.lines().collect();
        let count = Behaviour::Kick.schema().len();
        let title = format!("kick controller: {count} parameters, schema 0x");
        assert!(lines[0].starts_with(&title), "{}", lines[0]);
        assert_eq!(lines[1], "");
        let doc_column = lines[2].find("doc").unwrap();
        for (line, spec) in lines[3..].iter().zip(Behaviour::Kick.schema().params) {
            assert!(line.starts_with(spec.name));
            assert_eq!(&line[doc_column..], spec.doc.trim());
        }
        assert_eq!(lines.len(), 3 + Behaviour::Kick.schema().len());
    }
}
