//! `funnel-mrac check-airframe <FILE|-> [--set PATH=VALUE]... [--json]`: is this airframe file (`-`: standard
//! input), with these plant-only overrides, one the core accepts?
//!
//! With `--json` the answer is one line on standard output: the normalized airframe (every field, in the core's
//! order, numbers as the core read them) or `{"field": …, "rule": …, "message": …}` naming the offending value by
//! its JSON path. Exit status 0 when valid, 1 when not (or unreadable), 2 on bad usage.

use std::io::Read;
use std::process::ExitCode;

use funnel_mrac::ConfigError;
use funnel_mrac_cli::{check_airframe, Override};

const USAGE: &str = "usage: funnel-mrac check-airframe <FILE|-> [--set PATH=VALUE]... [--json]";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.split_first() {
        Some((command, rest)) if command == "check-airframe" => check(rest),
        Some((command, _)) if command == "--help" || command == "-h" => {
            println!("{USAGE}");
            ExitCode::SUCCESS
        }
        Some((command, _)) => usage(&format!("unknown command {command:?}")),
        None => usage("expected a command"),
    }
}

fn check(args: &[String]) -> ExitCode {
    let mut file = None;
    let mut overrides = Vec::new();
    let mut json = false;
    let mut args = args.iter();
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--json" => json = true,
            "--set" => match args.next().and_then(|a| Override::parse(a)) {
                Some(o) => overrides.push(o),
                None => return usage("--set takes PATH=VALUE, e.g. --set mass=2.5"),
            },
            _ if file.is_none() && (arg == "-" || !arg.starts_with('-')) => file = Some(arg.as_str()),
            _ => return usage(&format!("unexpected argument {arg:?}")),
        }
    }
    let Some(file) = file else {
        return usage("expected the airframe file (or - for standard input)");
    };
    let verdict = read(file).and_then(|text| check_airframe(&text, &overrides));
    match (verdict, json) {
        (Ok(airframe), true) => {
            println!(
                "{}",
                serde_json::to_string(&airframe).expect("an airframe serializes")
            );
            ExitCode::SUCCESS
        }
        (Ok(airframe), false) => {
            println!(
                "{file}: airframe `{}` with {} motors is valid",
                airframe.name,
                airframe.motor_count()
            );
            ExitCode::SUCCESS
        }
        (Err(e), true) => {
            let error = serde_json::json!({"field": e.field, "rule": e.rule, "message": e.to_string()});
            println!("{error}");
            ExitCode::from(1)
        }
        (Err(e), false) => {
            eprintln!("funnel-mrac: {file}: {e}");
            ExitCode::from(1)
        }
    }
}

fn read(file: &str) -> Result<String, ConfigError> {
    let mut text = String::new();
    let read = if file == "-" {
        std::io::stdin().read_to_string(&mut text).map(|_| ())
    } else {
        std::fs::read_to_string(file).map(|t| text = t)
    };
    read.map(|()| text)
        .map_err(|e| ConfigError::new(file, format!("cannot read the airframe file: {e}")))
}

fn usage(why: &str) -> ExitCode {
    eprintln!("funnel-mrac: {why}\n{USAGE}");
    ExitCode::from(2)
}
