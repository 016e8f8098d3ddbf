//! The `fleetplan` binary: parses the command line and hands over to [`fleetplan::cli`].

use std::process::ExitCode;

use clap::Parser;
use fleetplan::cli::{self, Cli};

fn main() -> ExitCode {
    let arguments = Cli::parse();
    match cli::run(&arguments, &mut std::io::stdout().lock()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("error: {error:#}");
            ExitCode::from(cli::exit_code(&error))
        }
    }
}
