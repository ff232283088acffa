//! `bauv completions` and `bauv man`: the command line described for shells and `man`.

use std::io::Write;

use clap::{Args, CommandFactory};

use super::Cli;
use super::error::{CommandError, CommandResult};

#[derive(Args, Debug)]
pub struct CompletionsArgs {
    /// The shell
    #[arg(value_enum)]
    shell: clap_complete::Shell,
}

/// Runs `bauv completions`.
pub fn completions(a: CompletionsArgs, stdout: &mut dyn Write) -> CommandResult<()> {
    let mut script = Vec::new();
    clap_complete::generate(a.shell, &mut Cli::command(), "bauv", &mut script);
    stdout
        .write_all(&script)
        .and_then(|_| stdout.flush())
        .map_err(CommandError::Stdout)
}

/// Runs `bauv man`.
pub fn man(stdout: &mut dyn Write) -> CommandResult<()> {
    let mut page = Vec::new();
    clap_mangen::Man::new(Cli::command())
        .render(&mut page)
        .map_err(CommandError::Stdout)?;
    stdout
        .write_all(&page)
        .and_then(|_| stdout.flush())
        .map_err(CommandError::Stdout)
}
