use clap::Parser;

fn main() {
    let cli = omis::cli::Cli::parse();
    if let Err(e) = omis::cli::run(cli) {
        // One line: the error chain joined.
        eprintln!("error: {}", format!("{e:#}").replace('\n', " "));
        std::process::exit(1);
    }
}
