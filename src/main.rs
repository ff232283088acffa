//! The `bauv` command line ([`cli`]): arguments parsed, one command run, its error printed
//! with its exit code.
#![allow(rustdoc::broken_intra_doc_links)] // doc comments double as --help text, units in brackets

mod cli;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    // A closed standard output must fail the command, not swallow its output.
    let stdout_closed = !cli::terminal::descriptor_open(1);
    cli::terminal::clean_up_on_signal();
    let cli = match cli::Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                return match e.print() {
                    Ok(()) => ExitCode::SUCCESS,
                    Err(err) => {
                        cli::terminal::note(&format!("error: writing to standard output: {err}"));
                        ExitCode::FAILURE
                    }
                };
            }
            if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
                let _ = e.print();
                return ExitCode::from(2);
            }
            // One line: clap's first line names the option and the bad value; where it ends
            // in a colon, the indented lines after it name what is missing.
            let text = e.render().to_string();
            let mut lines = text.lines();
            let mut line = lines.next().unwrap_or("error: bad arguments").to_string();
            if line.ends_with(':') {
                let named: Vec<&str> = lines
                    .take_while(|l| l.starts_with(' '))
                    .map(str::trim)
                    .collect();
                line = format!("{} {}", line, named.join(", "));
            }
            cli::terminal::note(&bauv::error::printable(&line));
            return ExitCode::from(2);
        }
    };
    match cli::run(cli.command, stdout_closed) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            cli::terminal::note(&format!(
                "error: {}",
                bauv::error::printable(&e.to_string())
            ));
            ExitCode::from(e.exit_code())
        }
    }
}
