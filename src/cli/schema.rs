//! `bauv schema`: the JSON Schema of a study file or of a report's `results.json`.

use std::io::Write;

use clap::{Args, ValueEnum};

use super::error::{CommandError, CommandResult};

#[derive(Args, Debug)]
pub struct SchemaArgs {
    /// Which file's schema: a study file or a report's results.json
    #[arg(value_enum)]
    file: SchemaFile,
}

/// The files bauv has a schema for.
#[derive(ValueEnum, Clone, Copy, Debug)]
enum SchemaFile {
    /// A study file (`studies/*.json`), as `bauv report` reads it
    Study,
    /// A report's `results.json`, as `bauv redraw` reads it
    Results,
}

/// Runs `bauv schema`: the schema on standard output (what `schemas/<file>.schema.json`
/// holds).
pub fn run(a: SchemaArgs, stdout: &mut dyn Write) -> CommandResult<()> {
    let schema = match a.file {
        SchemaFile::Study => bauv::schema::study(),
        SchemaFile::Results => bauv::schema::results(),
    };
    stdout
        .write_all(bauv::schema::to_text(&schema).as_bytes())
        .and_then(|_| stdout.flush())
        .map_err(CommandError::Stdout)
}
