//! `c-abi-bench`: the controller tick through the FMU's exported C ABI, in-process.
//!
//! Loads `<fmu-dir>/binaries/linux64/<modelIdentifier>.so` (an extracted `build/FunnelMRAC.fmu`), and per
//! timed tick does what a master does: `fmi2SetReal` of the 13 measurement inputs, `fmi2DoStep(t, 5 ms)`,
//! `fmi2GetReal` of every Real output and `fmi2GetInteger` of every Integer/Enumeration output. The inputs are
//! the recorded lemniscate flight that the criterion core bench replays (`benches/support/flight.rs`), so the
//! two figures time the same ticks. One sample = one whole 21.5 s mission (4300 ticks) after an untimed
//! `fmi2Reset` + initialization; the report is ns per tick for each sample, as JSON on stdout.
//!
//! Before timing, an untimed pass checks that the FMU's `motor.thrust[1..8]` equal the core crate's for the
//! same ticks: a fast FMU that computes something else would make the figure meaningless.
use std::ffi::{c_int, c_uint};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use funnel_mrac::controller::ReferenceInput;
use funnel_mrac::{ControllerKind, Measurement};
use model_description::{BaseType, ModelDescription};
use serde::Serialize;

mod fmi;
mod model_description;

#[path = "../../../benches/support/flight.rs"]
mod flight;

const INPUTS: [&str; 13] = [
    "pos.x", "pos.y", "pos.z", "vel.x", "vel.y", "vel.z", "quat.w", "quat.x", "quat.y", "quat.z", "omega.x",
    "omega.y", "omega.z",
];
const THRUSTS: [&str; 8] = [
    "motor.thrust[1]",
    "motor.thrust[2]",
    "motor.thrust[3]",
    "motor.thrust[4]",
    "motor.thrust[5]",
    "motor.thrust[6]",
    "motor.thrust[7]",
    "motor.thrust[8]",
];

const USAGE: &str = "usage: c-abi-bench --fmu-dir <extracted FMU> [--samples N] [--warmup N] \
[--kinds funnel,classical] [--dump-measurements <dir>] [--ticks N] [--no-thrusts-only]

Times fmi2SetReal + fmi2DoStep + fmi2GetReal/GetInteger per 5 ms tick over whole recorded missions and prints
JSON: {\"kinds\": {\"funnel\": {\"ns_per_step\": [...], ...}, ...}}. --dump-measurements writes <dir>/<kind>.csv
with the replayed inputs (one tick per row) for the Python fmpy benchmark.";

struct Args {
    fmu_dir: PathBuf,
    samples: usize,
    warmup: usize,
    kinds: Vec<ControllerKind>,
    dump: Option<PathBuf>,
    /// Ticks replayed per sample: the whole mission unless shortened for a smoke test.
    ticks: usize,
    /// Also time each sample reading only the 8 thrusts (off for instruction counting, where every extra
    /// pass would change the calls per tick).
    thrusts_only: bool,
}

fn parse_args() -> Result<Args, String> {
    let mut fmu_dir = None;
    let mut samples = 30;
    let mut warmup = 2;
    let mut kinds = vec![ControllerKind::Funnel, ControllerKind::Classical];
    let mut dump = None;
    let mut ticks = flight::mission_ticks();
    let mut thrusts_only = true;
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || {
            it.next()
                .ok_or_else(|| format!("{flag} needs a value\n\n{USAGE}"))
        };
        match flag.as_str() {
            "--fmu-dir" => fmu_dir = Some(PathBuf::from(value()?)),
            "--samples" => samples = count(&flag, &value()?, 1)?,
            "--warmup" => warmup = count(&flag, &value()?, 0)?,
            "--kinds" => {
                kinds = value()?
                    .split(',')
                    .map(|k| match k {
                        "funnel" => Ok(ControllerKind::Funnel),
                        "classical" => Ok(ControllerKind::Classical),
                        "baseline" => Ok(ControllerKind::Baseline),
                        other => Err(format!(
                            "--kinds: unknown controller `{other}` (funnel, classical, baseline)"
                        )),
                    })
                    .collect::<Result<_, _>>()?
            }
            "--dump-measurements" => dump = Some(PathBuf::from(value()?)),
            "--no-thrusts-only" => thrusts_only = false,
            "--ticks" => {
                ticks = count(&flag, &value()?, 1)?;
                if ticks > flight::mission_ticks() {
                    return Err(format!(
                        "--ticks: at most {} (the whole mission)",
                        flight::mission_ticks()
                    ));
                }
            }
            "-h" | "--help" => return Err(USAGE.to_owned()),
            other => return Err(format!("unknown argument `{other}`\n\n{USAGE}")),
        }
    }
    let fmu_dir = fmu_dir.ok_or_else(|| format!("--fmu-dir is required\n\n{USAGE}"))?;
    Ok(Args {
        fmu_dir,
        samples,
        warmup,
        kinds,
        dump,
        ticks,
        thrusts_only,
    })
}

fn count(flag: &str, text: &str, min: usize) -> Result<usize, String> {
    match text.parse::<usize>() {
        Ok(n) if n >= min => Ok(n),
        _ => Err(format!("{flag} needs an integer ≥ {min}, got `{text}`")),
    }
}

/// `file://` URI of a directory, percent-encoding what RFC 3986 does not allow in a path.
fn file_uri(dir: &Path) -> String {
    let mut uri = String::from("file://");
    for b in dir.to_string_lossy().bytes() {
        if b.is_ascii_alphanumeric() || b"/-._~".contains(&b) {
            uri.push(b as char);
        } else {
            uri.push_str(&format!("%{b:02X}"));
        }
    }
    uri.push('/');
    uri
}

fn inputs_of(m: &Measurement) -> [f64; 13] {
    let (p, v, q, w) = (m.position, m.velocity, m.quaternion, m.omega);
    [
        p.x, p.y, p.z, v.x, v.y, v.z, q[0], q[1], q[2], q[3], w.x, w.y, w.z,
    ]
}

/// Value references and buffers of one tick.
struct Io {
    inputs: Vec<c_uint>,
    reals: Vec<c_uint>,
    integers: Vec<c_uint>,
    thrust_slots: Vec<usize>,
    /// Value references of `motor.thrust[1..8]`: all a flight computer needs to read per tick.
    thrusts: Vec<c_uint>,
    kind_parameter: Option<(c_uint, model_description::Variable)>,
}

impl Io {
    fn new(md: &ModelDescription) -> Result<Self, String> {
        let inputs = md.real_refs(&INPUTS).map_err(|e| e.to_string())?;
        let real_outputs = md.outputs(&[BaseType::Real]);
        let reals: Vec<c_uint> = real_outputs.iter().map(|v| v.value_reference).collect();
        let thrust_slots: Vec<usize> = THRUSTS
            .iter()
            .map(|t| {
                real_outputs
                    .iter()
                    .position(|v| v.name == *t)
                    .ok_or_else(|| format!("the FMU declares no Real output `{t}`"))
            })
            .collect::<Result<_, _>>()?;
        let integers = md
            .outputs(&[BaseType::Integer, BaseType::Enumeration])
            .iter()
            .map(|v| v.value_reference)
            .collect();
        let kind_parameter = md
            .variable("controller")
            .ok()
            .map(|v| (v.value_reference, v.clone()));
        let thrusts = thrust_slots.iter().map(|i| reals[*i]).collect();
        Ok(Self {
            inputs,
            reals,
            integers,
            thrust_slots,
            thrusts,
            kind_parameter,
        })
    }

    /// The value of the `controller` parameter for `kind`: the enumeration item, or the master's 1/2/3 codes.
    fn kind_value(&self, kind: ControllerKind) -> Result<Option<(c_uint, c_int)>, String> {
        let Some((vr, v)) = &self.kind_parameter else {
            return Ok(None);
        };
        let value = match v.base_type {
            BaseType::Enumeration => *v.items.get(kind.name()).ok_or_else(|| {
                format!(
                    "parameter `controller` has no item `{}` (items: {:?})",
                    kind.name(),
                    v.items
                )
            })?,
            BaseType::Integer => match kind {
                ControllerKind::Funnel => 1,
                ControllerKind::Classical => 2,
                ControllerKind::Baseline => 3,
            },
            other => {
                return Err(format!(
                    "parameter `controller` is {other:?}, expected Enumeration"
                ))
            }
        };
        Ok(Some((*vr, value)))
    }
}

/// Brings the instance to the start of a run of `kind`, fed with the first tick's measurement.
fn start_run(
    fmu: &mut fmi::Instance,
    io: &Io,
    kind: ControllerKind,
    first: &Measurement,
    reset: bool,
) -> Result<(), String> {
    if reset {
        fmu.reset().map_err(|e| e.to_string())?;
    }
    if let Some((vr, value)) = io.kind_value(kind)? {
        fmu.set_integer(&[vr], &[value]).map_err(|e| e.to_string())?;
    }
    fmu.setup_experiment(0.0, flight::HORIZON)
        .map_err(|e| e.to_string())?;
    fmu.enter_initialization_mode().map_err(|e| e.to_string())?;
    fmu.set_real(&io.inputs, &inputs_of(first))
        .map_err(|e| e.to_string())?;
    fmu.exit_initialization_mode().map_err(|e| e.to_string())
}

#[derive(Serialize)]
struct KindReport {
    ns_per_step: Vec<f64>,
    /// The same tick reading only `motor.thrust[1..8]` (no other outputs, no Integer).
    ns_per_step_thrusts_only: Vec<f64>,
    /// max |thrust_FMU − thrust_core| over the verification pass, N.
    max_thrust_diff_vs_core: f64,
    /// Mean ns per call over one mission, each call timed on its own.
    breakdown_ns: Breakdown,
}

#[derive(Serialize)]
struct Breakdown {
    set_real: f64,
    do_step: f64,
    get_real: f64,
    get_integer: f64,
}

#[derive(Serialize)]
struct Report {
    library: String,
    guid: String,
    steps_per_sample: usize,
    warmup_samples: usize,
    real_outputs_per_step: usize,
    integer_outputs_per_step: usize,
    kinds: std::collections::BTreeMap<String, KindReport>,
}

fn bench_kind(
    fmu: &mut fmi::Instance,
    io: &Io,
    kind: ControllerKind,
    args: &Args,
    first_run: &mut bool,
) -> Result<KindReport, String> {
    let ticks = flight::record_ticks(kind, args.ticks);
    if let Some(dir) = &args.dump {
        dump(dir, kind, &ticks)?;
    }
    let mut reals = vec![0.0; io.reals.len()];
    let mut ints: Vec<c_int> = vec![0; io.integers.len()];

    // Verification pass (untimed): the FMU must fly the same numbers as the core crate.
    let mut core = flight::reference_controller(kind);
    start_run(fmu, io, kind, &ticks[0], !*first_run)?;
    *first_run = false;
    let mut max_diff = 0.0f64;
    for (k, m) in ticks.iter().enumerate() {
        let expected = core
            .step(m, &ReferenceInput::Mission, flight::STEP)
            .map_err(|e| format!("core refused tick {k}: {e}"))?
            .motor_thrust;
        fmu.set_real(&io.inputs, &inputs_of(m))
            .map_err(|e| e.to_string())?;
        fmu.do_step(k as f64 * flight::STEP, flight::STEP)
            .map_err(|e| format!("tick {k}: {e}"))?;
        fmu.get_real(&io.reals, &mut reals).map_err(|e| e.to_string())?;
        for (slot, want) in io.thrust_slots.iter().zip(expected.iter()) {
            max_diff = max_diff.max((reals[*slot] - want).abs());
        }
    }

    let mut ns_per_step = Vec::with_capacity(args.samples);
    let mut ns_thrusts_only = Vec::with_capacity(args.samples);
    let inputs: Vec<[f64; 13]> = ticks.iter().map(inputs_of).collect();
    let mut thrusts = [0.0; 8];
    for sample in 0..args.warmup + args.samples {
        // The same mission reading only the 8 thrusts, in the same sample so that the two figures share
        // the machine's conditions.
        let elapsed_thrusts = if args.thrusts_only {
            start_run(fmu, io, kind, &ticks[0], true)?;
            let start = Instant::now();
            for (k, x) in inputs.iter().enumerate() {
                fmu.set_real(&io.inputs, x).map_err(|e| e.to_string())?;
                fmu.do_step(k as f64 * flight::STEP, flight::STEP)
                    .map_err(|e| format!("tick {k}: {e}"))?;
                fmu.get_real(&io.thrusts, &mut thrusts)
                    .map_err(|e| e.to_string())?;
            }
            let elapsed = start.elapsed();
            std::hint::black_box(&thrusts);
            Some(elapsed)
        } else {
            None
        };

        start_run(fmu, io, kind, &ticks[0], true)?;
        let start = Instant::now();
        for (k, x) in inputs.iter().enumerate() {
            fmu.set_real(&io.inputs, x).map_err(|e| e.to_string())?;
            fmu.do_step(k as f64 * flight::STEP, flight::STEP)
                .map_err(|e| format!("tick {k}: {e}"))?;
            fmu.get_real(&io.reals, &mut reals).map_err(|e| e.to_string())?;
            fmu.get_integer(&io.integers, &mut ints)
                .map_err(|e| e.to_string())?;
        }
        let elapsed = start.elapsed();
        std::hint::black_box((&reals, &ints));
        if sample >= args.warmup {
            ns_per_step.push(elapsed.as_nanos() as f64 / ticks.len() as f64);
            if let Some(e) = elapsed_thrusts {
                ns_thrusts_only.push(e.as_nanos() as f64 / ticks.len() as f64);
            }
        }
    }

    // Where the time of a tick goes: one more mission with every call timed on its own. The clock reads add
    // ≈ 20–40 ns per call, so these means sum to a little more than the batch figure above.
    start_run(fmu, io, kind, &ticks[0], true)?;
    let mut parts = [0u128; 4];
    for (k, m) in ticks.iter().enumerate() {
        let x = inputs_of(m);
        let t0 = Instant::now();
        fmu.set_real(&io.inputs, &x).map_err(|e| e.to_string())?;
        let t1 = Instant::now();
        fmu.do_step(k as f64 * flight::STEP, flight::STEP)
            .map_err(|e| format!("tick {k}: {e}"))?;
        let t2 = Instant::now();
        fmu.get_real(&io.reals, &mut reals).map_err(|e| e.to_string())?;
        let t3 = Instant::now();
        fmu.get_integer(&io.integers, &mut ints)
            .map_err(|e| e.to_string())?;
        let t4 = Instant::now();
        for (slot, (a, b)) in parts.iter_mut().zip([(t0, t1), (t1, t2), (t2, t3), (t3, t4)]) {
            *slot += (b - a).as_nanos();
        }
    }
    let per_tick = |total: u128| total as f64 / ticks.len() as f64;
    fmu.terminate().map_err(|e| e.to_string())?;
    Ok(KindReport {
        ns_per_step,
        ns_per_step_thrusts_only: ns_thrusts_only,
        max_thrust_diff_vs_core: max_diff,
        breakdown_ns: Breakdown {
            set_real: per_tick(parts[0]),
            do_step: per_tick(parts[1]),
            get_real: per_tick(parts[2]),
            get_integer: per_tick(parts[3]),
        },
    })
}

fn dump(dir: &Path, kind: ControllerKind, ticks: &[Measurement]) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let path = dir.join(format!("{}.csv", kind.name()));
    let mut text = INPUTS.join(",");
    text.push('\n');
    for m in ticks {
        let row: Vec<String> = inputs_of(m).iter().map(|x| format!("{x:.17e}")).collect();
        text.push_str(&row.join(","));
        text.push('\n');
    }
    std::fs::write(&path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

fn run(args: &Args) -> Result<Report, String> {
    let md =
        ModelDescription::from_file(&args.fmu_dir.join("modelDescription.xml")).map_err(|e| e.to_string())?;
    let library = args
        .fmu_dir
        .join("binaries")
        .join("linux64")
        .join(format!("{}.so", md.model_identifier));
    let dir = args
        .fmu_dir
        .canonicalize()
        .map_err(|e| format!("cannot resolve {}: {e}", args.fmu_dir.display()))?;
    let io = Io::new(&md)?;
    let mut fmu = fmi::Instance::new(
        &library,
        "c-abi-bench",
        &md.guid,
        &file_uri(&dir.join("resources")),
    )
    .map_err(|e| e.to_string())?;
    let mut first_run = true;
    let mut kinds = std::collections::BTreeMap::new();
    for kind in &args.kinds {
        let report = bench_kind(&mut fmu, &io, *kind, args, &mut first_run)?;
        let mut sorted = report.ns_per_step.clone();
        sorted.sort_by(f64::total_cmp);
        eprintln!(
            "c-abi {:<9} median {:>7.1} ns/step (min {:.1}, max {:.1}; {} samples of {} ticks), \
             thrust vs core max |Δ| = {:.3e} N",
            kind.name(),
            sorted[sorted.len() / 2],
            sorted[0],
            sorted[sorted.len() - 1],
            sorted.len(),
            args.ticks,
            report.max_thrust_diff_vs_core
        );
        kinds.insert(kind.name().to_owned(), report);
    }
    Ok(Report {
        library: library.display().to_string(),
        guid: md.guid.clone(),
        steps_per_sample: args.ticks,
        warmup_samples: args.warmup,
        real_outputs_per_step: io.reals.len(),
        integer_outputs_per_step: io.integers.len(),
        kinds,
    })
}

fn main() -> ExitCode {
    let args = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    match run(&args) {
        Ok(report) => {
            println!(
                "{}",
                serde_json::to_string_pretty(&report).expect("the report serializes")
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("c-abi-bench: {e}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_uri_is_absolute_and_percent_encoded() {
        assert_eq!(file_uri(Path::new("/tmp/a b/res")), "file:///tmp/a%20b/res/");
    }

    #[test]
    fn recorded_flight_has_one_measurement_per_tick() {
        let ticks = flight::record(ControllerKind::Classical);
        assert_eq!(ticks.len(), 4300);
        assert_eq!(inputs_of(&ticks[0])[..3], [0.0293, 0.0, -0.049]);
    }
}
