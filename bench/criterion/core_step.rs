//! One controller tick (outer + inner loop, h = 5 ms) through the core crate, funnel and classical.
//!
//! Each sample replays the recorded lemniscate flight (`support::flight`, tests/support) tick by tick; at the end of the
//! flight the controller is reset (untimed) and the replay starts over, so every timed tick sees a
//! measurement and a controller state from a real flight. Python's `bench` package reads criterion's
//! per-sample files (`target/criterion/core_step/<kind>/new/sample.json`) for median/min/max.
use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, Criterion};
use funnel_mrac::controller::ReferenceInput;
use funnel_mrac::ControllerKind;
use support::flight;

fn core_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("core_step");
    for kind in [ControllerKind::Funnel, ControllerKind::Classical] {
        let measurements = flight::record(kind);
        let mut controller = flight::reference_controller(kind);
        let mut tick = 0usize;
        group.bench_function(kind.name(), |b| {
            b.iter_custom(|iters| {
                let mut elapsed = Duration::ZERO;
                let mut left = iters;
                while left > 0 {
                    if tick == measurements.len() {
                        controller.reset();
                        tick = 0;
                    }
                    let run = left.min((measurements.len() - tick) as u64) as usize;
                    let start = Instant::now();
                    for m in &measurements[tick..tick + run] {
                        let out = controller
                            .step(black_box(m), &ReferenceInput::Mission, flight::STEP)
                            .expect("a replayed tick is accepted");
                        black_box(out.motor_thrust);
                    }
                    elapsed += start.elapsed();
                    tick += run;
                    left -= run as u64;
                }
                elapsed
            })
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    // Short but stable: 50 samples over 3 s per controller keep `make bench` quick; the spread is reported.
    config = Criterion::default()
        .sample_size(50)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    targets = core_step
}
criterion_main!(benches);
