//! Adaptive MVC with the estimator's fixed-size U-D kernel against the same controller on
//! the generic update: in closed loop over long runs, every command, status and estimate
//! must agree bit for bit (position and force modes, model sizes 5, 7 and 19, gating,
//! limits, a cap, and a set-point or measurement that goes non-finite).

use hydrac_control::bench_cases::signal;
use hydrac_control::{Controller, ModelConfig, Mvc, MvcConfig, MvcMode, StepStatus};

fn cases() -> Vec<(&'static str, MvcConfig)> {
    let position = MvcConfig::default();
    vec![
        ("position (4-14), n = 5", position.clone()),
        (
            "position, measured velocity, limits, cap, n = 5",
            MvcConfig {
                mode: MvcMode::Position {
                    c: 0.5,
                    dt_s: 0.001,
                    velocity_input: true,
                },
                u_limits: Some([-0.02, 0.02]),
                model: ModelConfig {
                    d_cap: Some(vec![50.0; 5]),
                    ..position.model.clone()
                },
                ..position.clone()
            },
        ),
        ("force (5-9), n = 7", MvcConfig::thesis_force()),
        (
            "position, na = 9, nb = 8, n = 19",
            MvcConfig {
                model: ModelConfig {
                    na: 9,
                    nb: 8,
                    ..position.model.clone()
                },
                ..position
            },
        ),
    ]
}

/// A closed loop around an integrator (position) or a first-order lag (force) with a
/// disturbance, a ±0.2 square-wave set-point, and estimation gated off in stretches.
fn run(mut c: Mvc, force: bool, steps: u64) -> Vec<(u64, String, Vec<u64>)> {
    let velocity_input = c.n_outputs() == 2;
    let mut y = vec![0.0; c.n_outputs()];
    let mut u = [0.0];
    c.start(&y, &u);
    let mut out = Vec::with_capacity(steps as usize);
    for t in 1..=steps {
        let d = signal(t, 0);
        if force {
            y[0] = 0.95 * y[0] + 0.05 * (2.0 * u[0] + 0.1 * d);
        } else {
            let v = 50.0 * u[0] + 0.01 * d;
            y[0] += 1e-3 * v;
            if velocity_input {
                y[1] = v;
            }
        }
        let mut w = if (t / 500) % 2 == 0 { 0.2 } else { -0.2 };
        if t == 7_777 {
            w = f64::NAN;
        }
        c.set_estimation_enabled(!(12_000..12_300).contains(&t));
        let status = c.step(&y, &[w], &mut u);
        let why = match status {
            StepStatus::Ok => String::new(),
            StepStatus::Held(r) | StepStatus::Failed(r) => r.to_string(),
        };
        let theta = c
            .model(0)
            .unwrap()
            .theta
            .iter()
            .map(|v| v.to_bits())
            .collect();
        out.push((u[0].to_bits(), why, theta));
    }
    out
}

#[test]
fn mvc_commands_match_the_generic_estimator_update() {
    for (name, cfg) in cases() {
        let force = matches!(cfg.mode, MvcMode::Force);
        let fast = Mvc::new(cfg.clone()).unwrap();
        let mut slow = Mvc::new(cfg).unwrap();
        slow.set_generic_estimator_update(true);
        let steps = 30_000;
        let (a, b) = (run(fast, force, steps), run(slow, force, steps));
        for (t, (x, y)) in a.iter().zip(&b).enumerate() {
            assert_eq!(x, y, "{name}: sample {}", t + 1);
        }
        let held = a.iter().filter(|s| !s.1.is_empty()).count();
        assert!(
            held < 100,
            "{name}: {held} held steps; the loop must exercise the full law"
        );
    }
}
