//! The `gi` command: see `gi --help`.

use clap::Parser;

fn main() {
    let cli = gi::cli::Cli::parse();
    if let Err(e) = gi::cli::run(cli) {
        // A closed pipe (`gi eos --csv | head`) is the reader's choice, not a failure.
        if e.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
        {
            return;
        }
        eprintln!("error: {e:#}");
        std::process::exit(2);
    }
}
