//! `flight-csv <columns> <out.csv>`: the CSV of the log that `sim.run.log` streams on stdin (a header line, then
//! float64 rows); see the library for the format. Exit status 2 on bad usage, 1 on bad input or a failed write.

use std::fs::File;
use std::io::stdin;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (columns, out) = match args.as_slice() {
        [columns, out] => match columns.parse::<usize>() {
            Ok(n) if n > 0 => (n, out),
            _ => return usage(&format!("<columns> must be a positive integer, got {columns:?}")),
        },
        _ => return usage("expected two arguments"),
    };
    let file = match File::create(out) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("flight-csv: cannot create {out}: {e}");
            return ExitCode::from(1);
        }
    };
    match flight_csv::convert(stdin().lock(), file, columns) {
        Ok(_) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("flight-csv: {out}: {e}");
            ExitCode::from(1)
        }
    }
}

fn usage(why: &str) -> ExitCode {
    eprintln!(
        "flight-csv: {why}\nusage: flight-csv <columns> <out.csv>  (header line + float64 rows on stdin)"
    );
    ExitCode::from(2)
}
