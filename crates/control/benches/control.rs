//! Benchmarks of one full adaptive control step (estimator update, design, law) of each
//! controller, on the set-ups in `hydrac_control::bench_cases`.

use hydrac_control::bench_cases::{gpc_mimo, gpc_siso_n2_60, mvc, step_once};
use hydrac_control::Controller;

fn main() {
    divan::main();
}

fn run(bencher: divan::Bencher, mut c: Box<dyn Controller>) {
    let p = c.n_outputs();
    let mut y = vec![0.0; p];
    let mut u = vec![0.0; c.n_inputs()];
    let w = vec![0.2; p * c.horizon()];
    c.start(&y, &u);
    let mut t = 0u64;
    // Warm up past the start-up of the estimator.
    for _ in 0..2000 {
        t += 1;
        step_once(c.as_mut(), t, &mut y, &w, &mut u);
    }
    bencher.bench_local(|| {
        t += 1;
        divan::black_box(step_once(c.as_mut(), t, &mut y, &w, &mut u));
    });
}

/// SISO adaptive GPC, na = nb = 3, N2 = 60, Nu = 1 (target < 1 µs).
#[divan::bench(sample_count = 300, sample_size = 100)]
fn gpc_siso_n2_60_step(b: divan::Bencher) {
    run(b, Box::new(gpc_siso_n2_60()));
}

/// MIMO adaptive GPC, two 6th-order channels, N2 = 27, Nu = 1 (target < 5 µs).
#[divan::bench(sample_count = 300, sample_size = 50)]
fn gpc_mimo_n2_27_step(b: divan::Bencher) {
    run(b, Box::new(gpc_mimo(27)));
}

/// MIMO adaptive GPC, two 6th-order channels, N2 = 17, Nu = 1.
#[divan::bench(sample_count = 300, sample_size = 50)]
fn gpc_mimo_n2_17_step(b: divan::Bencher) {
    run(b, Box::new(gpc_mimo(17)));
}

/// MVC position control (4-13) with its 5-parameter estimator (target < 150 ns).
#[divan::bench(sample_count = 300, sample_size = 200)]
fn mvc_step(b: divan::Bencher) {
    run(b, Box::new(mvc()));
}
