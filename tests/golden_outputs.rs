//! Regression lock on the controller's numbers: long deterministic runs (rigid-body X8 flights of every law,
//! and ticks fed random measurements) digested bit for bit and compared with `tests/golden/digests.json`.
//!
//! A refactoring that claims "behaviour unchanged" must leave every digest as it is. A change that moves
//! numbers on purpose re-blesses the file (`FUNNEL_MRAC_BLESS=1 cargo test --test golden_outputs`) and says
//! by how much the flights moved: `FUNNEL_MRAC_TRACE_DIR=dir` writes each run's per-tick thrusts and λ_sat
//! so two builds can be compared.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::PathBuf;

use funnel_mrac::controller::{ExternalReference, ReferenceInput, StepOutput};
use funnel_mrac::{Airframe, Controller, ControllerKind, Gains, Measurement, Mission, DEFAULT_MISSION};
use nalgebra::{UnitQuaternion, Vector3};
use support::RigidBody;

const STEP: f64 = 0.005;
const GOLDEN: &str = "tests/golden/digests.json";

/// FNV-1a over the JSON of every tick's output and next state: serde_json writes each f64 in its shortest
/// round-trip form, so any change of a single bit in any number changes the digest.
struct Digest {
    hash: u64,
    trace: Vec<String>,
}

impl Digest {
    fn new() -> Self {
        Self {
            hash: 0xcbf2_9ce4_8422_2325,
            trace: Vec::new(),
        }
    }

    fn absorb(&mut self, controller: &Controller, out: &StepOutput) {
        let bytes = serde_json::to_vec(&(out, controller.state())).expect("outputs serialize");
        for b in bytes {
            self.hash ^= u64::from(b);
            self.hash = self.hash.wrapping_mul(0x0000_0100_0000_01b3);
        }
        if std::env::var_os("FUNNEL_MRAC_TRACE_DIR").is_some() {
            self.trace.push(
                serde_json::to_string(&(out.motor_thrust, out.diagnostics.lambda_sat)).expect("serializes"),
            );
        }
    }

    fn finish(self, name: &str) -> String {
        if let Some(dir) = std::env::var_os("FUNNEL_MRAC_TRACE_DIR") {
            let path = PathBuf::from(dir).join(format!("{name}.jsonl"));
            let mut f = std::fs::File::create(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            for line in &self.trace {
                writeln!(f, "{line}").expect("trace written");
            }
        }
        format!("{:016x}", self.hash)
    }
}

fn controller(kind: ControllerKind) -> Controller {
    let mission = Mission::from_json_str(DEFAULT_MISSION).expect("the shipped mission parses");
    Controller::new(&Gains::reference(kind), &Airframe::x8(), Some(&mission))
        .expect("the reference gains are valid")
}

/// The 21.5-s lemniscate on the rigid X8, optionally with a constant extra weight (a crude payload).
fn flight(kind: ControllerKind, extra_mass: f64) -> Digest {
    let mut controller = controller(kind);
    let mut plant = RigidBody::x8(2.025);
    plant.external_force.z = extra_mass * 9.80665;
    let mut digest = Digest::new();
    for _ in 0..4300 {
        let out = controller
            .step(&plant.measurement(), &ReferenceInput::Mission, STEP)
            .expect("the flight's ticks are accepted");
        digest.absorb(&controller, &out);
        plant.advance(&out.motor_thrust, STEP, 5);
    }
    digest
}

/// splitmix64: a fixed, dependency-free stream so the random runs are the same on every machine.
struct Stream(u64);

impl Stream {
    fn uniform(&mut self, half_width: f64) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        ((z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0) * half_width
    }

    fn vector(&mut self, half_width: f64) -> Vector3<f64> {
        Vector3::new(
            self.uniform(half_width),
            self.uniform(half_width),
            self.uniform(half_width),
        )
    }
}

/// Measurements that jump at random around the mission: every branch of the laws (η bounds, projection,
/// the safety mechanism, saturation) gets visited, unlike in a smooth flight. Every third tick takes an
/// external reference.
fn random_ticks(kind: ControllerKind, seed: u64, ticks: usize) -> Digest {
    let mut controller = controller(kind);
    let mut stream = Stream(seed);
    let mut digest = Digest::new();
    for k in 0..ticks {
        let attitude =
            UnitQuaternion::from_euler_angles(stream.uniform(0.4), stream.uniform(0.4), stream.uniform(3.0));
        let q = attitude.quaternion();
        let m = Measurement {
            position: stream.vector(1.5),
            velocity: stream.vector(2.0),
            quaternion: [q.w, q.i, q.j, q.k],
            omega: stream.vector(1.0),
        };
        let reference = if k % 3 == 2 {
            ReferenceInput::External(ExternalReference {
                position: stream.vector(1.0),
                velocity: stream.vector(1.0),
                acceleration: stream.vector(1.0),
                yaw: stream.uniform(3.0),
            })
        } else {
            ReferenceInput::Mission
        };
        let out = controller
            .step(&m, &reference, STEP)
            .expect("random finite ticks are accepted");
        digest.absorb(&controller, &out);
    }
    digest
}

fn digests() -> BTreeMap<String, String> {
    let mut runs = BTreeMap::new();
    for kind in [
        ControllerKind::Funnel,
        ControllerKind::Classical,
        ControllerKind::Baseline,
    ] {
        let name = format!("flight-{}", kind.name());
        runs.insert(name.clone(), flight(kind, 0.0).finish(&name));
    }
    let name = "flight-funnel-payload".to_string();
    runs.insert(name.clone(), flight(ControllerKind::Funnel, 0.6).finish(&name));
    for kind in [ControllerKind::Funnel, ControllerKind::Classical] {
        let name = format!("random-{}", kind.name());
        runs.insert(name.clone(), random_ticks(kind, 0x5eed, 3000).finish(&name));
    }
    runs
}

#[test]
fn long_runs_reproduce_the_golden_digests() {
    let actual = digests();
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(GOLDEN);
    if std::env::var_os("FUNNEL_MRAC_BLESS").is_some() {
        let text = serde_json::to_string_pretty(&actual).expect("serializes") + "\n";
        std::fs::write(&path, text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        return;
    }
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "{}: {e}; write it with FUNNEL_MRAC_BLESS=1 cargo test --test golden_outputs",
            path.display()
        )
    });
    let expected: BTreeMap<String, String> = serde_json::from_str(&text).expect("golden file parses");
    assert_eq!(
        actual, expected,
        "controller outputs changed bit-wise against {GOLDEN}"
    );
}
