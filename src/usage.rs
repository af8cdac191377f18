//! Command-line usage errors on one line, like the configuration errors.
//!
//! clap reports a bad command line over several lines (the error, a tip,
//! the usage, a pointer to `--help`); binc folds them into one line that
//! names the argument and what is allowed, and exits 2 through
//! [`crate::args::BadArgument`].

use clap::Parser;
use clap::error::ErrorKind;

/// Parses the command line. Help and version requests print and exit as
/// clap does (a bare `binc` prints the help, with status 2); every other
/// error comes back as one line.
pub fn parse<P: Parser>() -> Result<P, crate::args::BadArgument> {
    parse_from(std::env::args_os())
}

/// [`parse`] of given arguments (the first is the program name).
pub fn parse_from<P: Parser, I, T>(args: I) -> Result<P, crate::args::BadArgument>
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let args: Vec<std::ffi::OsString> = args.into_iter().map(Into::into).collect();
    P::try_parse_from(&args).map_err(|e| match e.kind() {
        ErrorKind::DisplayHelp | ErrorKind::DisplayVersion | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            e.exit()
        }
        ErrorKind::InvalidSubcommand | ErrorKind::MissingSubcommand => {
            let commands = subcommands(P::command(), &args);
            crate::args::BadArgument(one_line(&e.render().to_string(), Some(format!("commands: {commands}"))))
        }
        _ => crate::args::BadArgument(one_line(&e.render().to_string(), None)),
    })
}

/// The subcommands allowed where the arguments stop naming subcommands.
fn subcommands(mut cmd: clap::Command, args: &[std::ffi::OsString]) -> String {
    for a in args.iter().skip(1) {
        match cmd.find_subcommand(a).cloned() {
            Some(sub) => cmd = sub,
            None if a.to_string_lossy().starts_with('-') => continue,
            None => break,
        }
    }
    let names: Vec<&str> = cmd.get_subcommands().map(|c| c.get_name()).filter(|n| *n != "help").collect();
    names.join(", ")
}

/// clap's rendering folded into one line: the error, then its tips, the
/// allowed values, the usage and `extra`, separated by `; `. The pointer to
/// `--help` becomes a last `see ... --help`.
fn one_line(rendered: &str, extra: Option<String>) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut usage = None;
    for line in rendered.lines().map(str::trim).filter(|l| !l.is_empty()) {
        if let Some(u) = line.strip_prefix("Usage: ") {
            usage = Some(u.trim().to_string());
            parts.push(format!("usage: {}", u.trim()));
        } else if line.starts_with("For more information") {
            continue;
        } else {
            let line = line.strip_prefix("error: ").unwrap_or(line);
            let line = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')).unwrap_or(line);
            // A line that ends in a colon introduces the next one.
            match parts.last_mut().filter(|p| p.ends_with(':')) {
                Some(p) => {
                    p.push(' ');
                    p.push_str(line);
                }
                None => parts.push(line.to_string()),
            }
        }
    }
    parts.extend(extra);
    let mut text = parts.join("; ");
    if let Some(u) = usage {
        // `binc run [OPTIONS] [FILE]` -> `binc run --help`.
        let words: Vec<&str> = u.split_whitespace().take_while(|w| !w.starts_with(['[', '<', '-'])).collect();
        text.push_str(&format!("; see {} --help", words.join(" ")));
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Parser, Debug)]
    #[command(name = "binc")]
    struct Demo {
        #[command(subcommand)]
        command: Sub,
    }

    #[derive(clap::Subcommand, Debug)]
    enum Sub {
        Run {
            #[arg(long)]
            force: bool,
            #[arg(long)]
            threads: Option<usize>,
        },
    }

    fn error(args: &[&str]) -> String {
        parse_from::<Demo, _, _>(args.iter().copied()).unwrap_err().0
    }

    #[test]
    fn usage_errors_are_one_line_naming_the_argument_and_what_is_allowed() {
        let e = error(&["binc", "run", "--forse"]);
        assert!(!e.contains('\n'), "{e}");
        assert!(e.starts_with("unexpected argument '--forse' found"), "{e}");
        assert!(e.contains("'--force'") && e.contains("usage: binc run"), "{e}");
        assert!(e.ends_with("see binc run --help"), "{e}");
        let e = error(&["binc", "run", "--threads", "many"]);
        assert!(!e.contains('\n') && e.contains("'many'") && e.contains("--threads"), "{e}");
        let e = error(&["binc", "fly"]);
        assert!(!e.contains('\n') && e.contains("'fly'") && e.contains("; commands: run; see binc --help"), "{e}");
    }
}
