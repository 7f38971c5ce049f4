use clap::Parser;

fn main() {
    let cli = omis::cmd::cli::Cli::parse();
    if let Err(e) = omis::cmd::cli::run(cli) {
        // A closed stdout (`omis info | head`) ends the command quietly.
        if e.chain().any(|c| c.downcast_ref::<std::io::Error>().is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)) {
            return;
        }
        // One line: the error chain joined.
        eprintln!("error: {}", format!("{e:#}").replace('\n', " "));
        std::process::exit(1);
    }
}
