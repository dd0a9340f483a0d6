//! `c-abi-bench`: the controller tick through the FMU's exported C ABI, in-process.
//!
//! Imports `build/FunnelMRAC.fmu` with the `fmi` crate (it unpacks the archive, parses modelDescription.xml,
//! loads `binaries/linux64/FunnelMRAC.so` and passes the resource URI and a logger), and per timed tick does
//! what a master does: `fmi2SetReal` of the 13 measurement inputs, `fmi2DoStep(t, 5 ms)`, `fmi2GetReal` of
//! every Real output and `fmi2GetInteger` of every Integer/Enumeration output. The inputs are the recorded
//! lemniscate flight that the criterion core bench replays (`support::flight`), so the two figures time the
//! same ticks. One sample = one whole 21.5 s mission (4300 ticks) after an untimed `fmi2Reset` +
//! initialization; the report is ns per tick for each sample, as JSON on stdout.
//!
//! Before timing, an untimed pass checks that the FMU's `motor.thrust[1..8]` equal the core crate's for the
//! same ticks: a fast FMU that computes something else would make the figure meaningless.
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::{Parser, ValueEnum};
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::schema::fmi2::{Causality, Fmi2ModelDescription, ScalarVariableElement};
use fmi::traits::FmiImport;
use funnel_mrac::controller::ReferenceInput;
use funnel_mrac::{ControllerKind, Measurement};
use serde::Serialize;
use support::flight;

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

/// Times fmi2SetReal + fmi2DoStep + fmi2GetReal/GetInteger per 5 ms tick over whole recorded missions and
/// prints JSON: {"kinds": {"funnel": {"ns_per_step": [...], ...}, ...}}.
#[derive(Parser)]
#[command(name = "c-abi-bench")]
struct Args {
    /// The FMU archive (build/FunnelMRAC.fmu).
    #[arg(long)]
    fmu: PathBuf,
    /// Timed samples (whole missions) per controller.
    #[arg(long, default_value_t = 30, value_parser = clap::value_parser!(u32).range(1..))]
    samples: u32,
    /// Untimed samples before them.
    #[arg(long, default_value_t = 2)]
    warmup: u32,
    /// Controllers to time, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "funnel,classical")]
    kinds: Vec<Kind>,
    /// Writes <dir>/<kind>.csv with the replayed inputs (one tick per row) for the Python fmpy benchmark.
    #[arg(long)]
    dump_measurements: Option<PathBuf>,
    /// Ticks replayed per sample: the whole mission unless shortened for a smoke test.
    #[arg(long, value_parser = ticks)]
    ticks: Option<usize>,
    /// Skip the second pass per sample that reads only the 8 thrusts (for instruction counting, where every
    /// extra pass would change the calls per tick).
    #[arg(long)]
    no_thrusts_only: bool,
    /// The FMU's `latency` parameter, s (latency compensation; the core it is checked against gets the same);
    /// 0 leaves the parameter at its start value.
    #[arg(long, default_value_t = 0.0)]
    latency: f64,
}

#[derive(Clone, Copy, ValueEnum)]
enum Kind {
    Funnel,
    Classical,
    Baseline,
}

impl From<Kind> for ControllerKind {
    fn from(k: Kind) -> Self {
        match k {
            Kind::Funnel => ControllerKind::Funnel,
            Kind::Classical => ControllerKind::Classical,
            Kind::Baseline => ControllerKind::Baseline,
        }
    }
}

fn ticks(text: &str) -> Result<usize, String> {
    let max = flight::mission_ticks();
    match text.parse::<usize>() {
        Ok(n) if (1..=max).contains(&n) => Ok(n),
        _ => Err(format!(
            "an integer from 1 to {max} (the whole mission), got `{text}`"
        )),
    }
}

fn inputs_of(m: &Measurement) -> [f64; 13] {
    let (p, v, q, w) = (m.position, m.velocity, m.quaternion, m.omega);
    [
        p.x, p.y, p.z, v.x, v.y, v.z, q[0], q[1], q[2], q[3], w.x, w.y, w.z,
    ]
}

/// Value references and buffers of one tick.
struct Io {
    inputs: Vec<u32>,
    reals: Vec<u32>,
    integers: Vec<u32>,
    thrust_slots: Vec<usize>,
    /// Value references of `motor.thrust[1..8]`: all a flight computer needs to read per tick.
    thrusts: Vec<u32>,
    /// Value reference of the `controller` parameter, if the FMU has one.
    kind_parameter: Option<u32>,
    /// Value reference of the `latency` parameter, if the FMU has one.
    latency_parameter: Option<u32>,
}

impl Io {
    fn new(md: &Fmi2ModelDescription) -> Result<Self, String> {
        let inputs = INPUTS
            .iter()
            .map(|name| {
                let v = md.model_variable_by_name(name).map_err(|e| e.to_string())?;
                match v.elem {
                    ScalarVariableElement::Real(_) => Ok(v.value_reference),
                    _ => Err(format!("input `{name}` is not a Real")),
                }
            })
            .collect::<Result<_, String>>()?;
        let outputs = || {
            md.get_model_variables()
                .filter(|v| v.causality == Causality::Output)
        };
        let real_outputs: Vec<_> = outputs()
            .filter(|v| matches!(v.elem, ScalarVariableElement::Real(_)))
            .collect();
        let reals: Vec<u32> = real_outputs.iter().map(|v| v.value_reference).collect();
        let thrust_slots: Vec<usize> = THRUSTS
            .iter()
            .map(|t| {
                real_outputs
                    .iter()
                    .position(|v| v.name == *t)
                    .ok_or_else(|| format!("the FMU declares no Real output `{t}`"))
            })
            .collect::<Result<_, _>>()?;
        let integers = outputs()
            .filter(|v| {
                matches!(
                    v.elem,
                    ScalarVariableElement::Integer(_) | ScalarVariableElement::Enumeration
                )
            })
            .map(|v| v.value_reference)
            .collect();
        let kind_parameter = match md.model_variable_by_name("controller") {
            Ok(v) if matches!(v.elem, ScalarVariableElement::Enumeration) => Some(v.value_reference),
            Ok(v) => {
                return Err(format!(
                    "parameter `controller` is {:?}, expected Enumeration",
                    v.elem
                ))
            }
            Err(_) => None,
        };
        let thrusts = thrust_slots.iter().map(|i| reals[*i]).collect();
        let latency_parameter = md
            .model_variable_by_name("latency")
            .ok()
            .filter(|v| matches!(v.elem, ScalarVariableElement::Real(_)))
            .map(|v| v.value_reference);
        Ok(Self {
            inputs,
            reals,
            integers,
            thrust_slots,
            thrusts,
            kind_parameter,
            latency_parameter,
        })
    }
}

/// The `ControllerKind` enumeration item of `kind` as the FMU declares it (funnel = 1, classical = 2,
/// baseline = 3). fmi 0.8's schema drops Enumeration item lists, so the values are written here; the
/// verification pass against the core (max |Δthrust|) is what shows that the FMU flew the same controller.
fn kind_value(kind: ControllerKind) -> i32 {
    match kind {
        ControllerKind::Funnel => 1,
        ControllerKind::Classical => 2,
        ControllerKind::Baseline => 3,
    }
}

/// Brings the instance to the start of a run of `kind`, fed with the first tick's measurement.
fn start_run(
    fmu: &mut InstanceCS,
    io: &Io,
    kind: ControllerKind,
    latency: f64,
    first: &Measurement,
    reset: bool,
) -> Result<(), String> {
    fn fail(what: &'static str) -> impl Fn(fmi::fmi2::Fmi2Error) -> String {
        move |e| format!("{what}: {e}")
    }
    if reset {
        fmu.reset().map_err(fail("fmi2Reset"))?;
    }
    if let Some(vr) = io.kind_parameter {
        fmu.set_integer(&[vr], &[kind_value(kind)])
            .map_err(fail("fmi2SetInteger(controller)"))?;
    }
    if latency > 0.0 {
        let vr = io
            .latency_parameter
            .ok_or("--latency: the FMU declares no Real parameter `latency`")?;
        fmu.set_real(&[vr], &[latency])
            .map_err(fail("fmi2SetReal(latency)"))?;
    }
    Common::setup_experiment(fmu, None, 0.0, Some(flight::HORIZON)).map_err(fail("fmi2SetupExperiment"))?;
    Common::enter_initialization_mode(fmu).map_err(fail("fmi2EnterInitializationMode"))?;
    fmu.set_real(&io.inputs, &inputs_of(first))
        .map_err(fail("fmi2SetReal"))?;
    Common::exit_initialization_mode(fmu)
        .map(|_| ())
        .map_err(fail("fmi2ExitInitializationMode"))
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
    kinds: BTreeMap<String, KindReport>,
}

fn bench_kind(
    fmu: &mut InstanceCS,
    io: &Io,
    kind: ControllerKind,
    args: &Args,
    n_ticks: usize,
    first_run: &mut bool,
) -> Result<KindReport, String> {
    let ticks = flight::record_ticks(kind, n_ticks);
    if let Some(dir) = &args.dump_measurements {
        dump(dir, kind, &ticks)?;
    }
    let mut reals = vec![0.0; io.reals.len()];
    let mut ints: Vec<i32> = vec![0; io.integers.len()];

    // Verification pass (untimed): the FMU must fly the same numbers as the core crate.
    let mut core = flight::reference_controller(kind)
        .with_latency(args.latency)
        .map_err(|e| format!("--latency: {e}"))?;
    start_run(fmu, io, kind, args.latency, &ticks[0], !*first_run)?;
    *first_run = false;
    let mut max_diff = 0.0f64;
    for (k, m) in ticks.iter().enumerate() {
        let expected = core
            .step(m, &ReferenceInput::Mission, flight::STEP)
            .map_err(|e| format!("core refused tick {k}: {e}"))?
            .motor_thrust;
        fmu.set_real(&io.inputs, &inputs_of(m))
            .map_err(|e| e.to_string())?;
        fmu.do_step(k as f64 * flight::STEP, flight::STEP, true)
            .map_err(|e| format!("tick {k}: {e}"))?;
        fmu.get_real(&io.reals, &mut reals).map_err(|e| e.to_string())?;
        for (slot, want) in io.thrust_slots.iter().zip(expected.iter()) {
            max_diff = max_diff.max((reals[*slot] - want).abs());
        }
    }

    let mut ns_per_step = Vec::with_capacity(args.samples as usize);
    let mut ns_thrusts_only = Vec::with_capacity(args.samples as usize);
    let inputs: Vec<[f64; 13]> = ticks.iter().map(inputs_of).collect();
    let mut thrusts = [0.0; 8];
    for sample in 0..args.warmup + args.samples {
        // The same mission reading only the 8 thrusts, in the same sample so that the two figures share
        // the machine's conditions.
        let elapsed_thrusts = if !args.no_thrusts_only {
            start_run(fmu, io, kind, args.latency, &ticks[0], true)?;
            let start = Instant::now();
            for (k, x) in inputs.iter().enumerate() {
                fmu.set_real(&io.inputs, x).map_err(|e| e.to_string())?;
                fmu.do_step(k as f64 * flight::STEP, flight::STEP, true)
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

        start_run(fmu, io, kind, args.latency, &ticks[0], true)?;
        let start = Instant::now();
        for (k, x) in inputs.iter().enumerate() {
            fmu.set_real(&io.inputs, x).map_err(|e| e.to_string())?;
            fmu.do_step(k as f64 * flight::STEP, flight::STEP, true)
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
    start_run(fmu, io, kind, args.latency, &ticks[0], true)?;
    let mut parts = [0u128; 4];
    for (k, m) in ticks.iter().enumerate() {
        let x = inputs_of(m);
        let t0 = Instant::now();
        fmu.set_real(&io.inputs, &x).map_err(|e| e.to_string())?;
        let t1 = Instant::now();
        fmu.do_step(k as f64 * flight::STEP, flight::STEP, true)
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
    Common::terminate(fmu).map_err(|e| e.to_string())?;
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
    let ticks = args.ticks.unwrap_or_else(flight::mission_ticks);
    let import: Fmi2Import = fmi::import::from_path(&args.fmu)
        .map_err(|e| format!("cannot import {}: {e}", args.fmu.display()))?;
    let md = import.model_description();
    let identifier = md
        .co_simulation
        .as_ref()
        .map(|cs| cs.model_identifier.clone())
        .ok_or_else(|| format!("{} is not a Co-Simulation FMU", args.fmu.display()))?;
    let library = import
        .archive_path()
        .join(import.shared_lib_path(&identifier).map_err(|e| e.to_string())?);
    let io = Io::new(md)?;
    // Logging off: what the FMU still reports (warnings, errors) reaches stderr through env_logger.
    let mut fmu = import
        .instantiate_cs("c-abi-bench", false, false)
        .map_err(|e| format!("fmi2Instantiate: {e}"))?;
    let mut first_run = true;
    let mut kinds = BTreeMap::new();
    for kind in args.kinds.iter().map(|k| ControllerKind::from(*k)) {
        let report = bench_kind(&mut fmu, &io, kind, args, ticks, &mut first_run)?;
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
            ticks,
            report.max_thrust_diff_vs_core
        );
        kinds.insert(kind.name().to_owned(), report);
    }
    Ok(Report {
        library: library.display().to_string(),
        guid: md.guid.clone(),
        steps_per_sample: ticks,
        warmup_samples: args.warmup as usize,
        real_outputs_per_step: io.reals.len(),
        integer_outputs_per_step: io.integers.len(),
        kinds,
    })
}

fn main() -> ExitCode {
    env_logger::Builder::new()
        .filter_level(log::LevelFilter::Warn)
        .init();
    let args = Args::parse();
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
    fn arguments_out_of_range_are_refused_with_the_range() {
        let too_many = Args::try_parse_from(["c-abi-bench", "--fmu", "x.fmu", "--ticks", "4301"]);
        let message = too_many.err().expect("4301 ticks must be refused").to_string();
        assert!(message.contains("from 1 to 4300"), "{message}");
        assert!(Args::try_parse_from(["c-abi-bench", "--fmu", "x.fmu", "--samples", "0"]).is_err());
        assert!(Args::try_parse_from(["c-abi-bench", "--fmu", "x.fmu", "--kinds", "pid"]).is_err());
        let ok = Args::try_parse_from(["c-abi-bench", "--fmu", "x.fmu", "--kinds", "funnel,baseline"])
            .expect("two known controllers");
        assert_eq!(ok.kinds.len(), 2);
    }

    #[test]
    fn recorded_flight_has_one_measurement_per_tick() {
        let ticks = flight::record(ControllerKind::Classical);
        assert_eq!(ticks.len(), 4300);
        assert_eq!(inputs_of(&ticks[0])[..3], [0.0293, 0.0, -0.049]);
    }
}
