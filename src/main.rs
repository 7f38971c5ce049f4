fn main() {
    let cli = match omis::cmd::cli::parse(std::env::args_os()) {
        Ok(cli) => cli,
        // clap prints help and version to stdout (exit 0) and usage errors,
        // one `error:` line and a usage hint, to stderr.
        Err(e) => {
            let code = if e.use_stderr() { omis::cmd::cli::USAGE_EXIT } else { 0 };
            let _ = e.print();
            std::process::exit(code);
        }
    };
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
