//! `Arm::measure` reports the contact forces of `Arm::derivative_and_forces` exactly, with
//! and without contact (without contact it skips the derivative evaluation), and adds the
//! configured, seeded sensor noise and nothing else.

use hydrac_plant::{Arm, ArmConfig, Plant};

/// Runs 0.4 s, checking every sample; returns the largest |force| seen, N.
fn forces_agree(arm: &mut Arm) -> f64 {
    let ix = arm.signal_index("fx").unwrap();
    let iy = arm.signal_index("fy").unwrap();
    let mut y = vec![0.0; arm.signal_names().len()];
    let mut max_f: f64 = 0.0;
    for k in 0..400 {
        let u = [if k < 200 { 4e-4 } else { -8e-4 }, 3e-4];
        arm.advance(&u, 1e-3).unwrap();
        arm.measure(&mut y);
        let (_, f) = arm.derivative_and_forces(&arm.state(), &u);
        assert_eq!([y[ix], y[iy]], f, "sample {k}");
        max_f = max_f.max(f[0].abs()).max(f[1].abs());
    }
    max_f
}

#[test]
fn measured_forces_are_the_derivatives_forces() {
    let mut free = Arm::new(ArmConfig::default()).unwrap();
    assert_eq!(forces_agree(&mut free), 0.0);
    // With a wall just beyond the start on x, the tip presses into it for part of the run.
    let mut walled = Arm::new(ArmConfig::default()).unwrap();
    walled.set_param("contact_x", 1.0).unwrap();
    let mut y = vec![0.0; walled.signal_names().len()];
    walled.measure(&mut y);
    let x0 = y[walled.signal_index("x").unwrap()];
    walled.set_param("wall_x", x0 + 1e-3).unwrap();
    let max_f = forces_agree(&mut walled);
    assert!(max_f > 1.0, "the tip never pressed the wall ({max_f} N)");
}

/// Measured minus exact, per signal, over `n` samples of an arm held still (spools at 0).
fn noise_samples(cfg: ArmConfig, n: usize) -> (Vec<&'static str>, Vec<Vec<f64>>) {
    let mut noisy = Arm::new(cfg.clone()).unwrap();
    let mut exact = Arm::new(ArmConfig {
        noise: Default::default(),
        ..cfg
    })
    .unwrap();
    let names = noisy.signal_names().to_vec();
    let (mut yn, mut ye) = (vec![0.0; names.len()], vec![0.0; names.len()]);
    let mut d = vec![Vec::with_capacity(n); names.len()];
    for _ in 0..n {
        noisy.advance(&[0.0, 0.0], 1e-3).unwrap();
        exact.advance(&[0.0, 0.0], 1e-3).unwrap();
        noisy.measure(&mut yn);
        exact.measure(&mut ye);
        for (i, di) in d.iter_mut().enumerate() {
            di.push(yn[i] - ye[i]);
        }
    }
    (names, d)
}

fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    (
        m,
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt(),
    )
}

#[test]
fn sensor_noise_has_the_configured_spread_and_touches_only_the_sensors() {
    let mut cfg = ArmConfig::default();
    cfg.noise.theta_std_deg = 0.01;
    cfg.noise.p_std_pa = 2.0e3;
    cfg.noise.seed = 42;
    let n = 20_000;
    let (names, d) = noise_samples(cfg.clone(), n);
    // 4-sigma bounds on the sample mean and standard deviation of n Gaussian samples.
    let tol_mean = |s: f64| 4.0 * s / (n as f64).sqrt();
    let tol_std = |s: f64| 4.0 * s / (2.0 * n as f64).sqrt();
    for (name, di) in names.iter().zip(&d) {
        let (m, s) = mean_std(di);
        let want = match *name {
            "theta1" | "theta2" => 0.01,
            "p_i1" | "p_o1" | "p_i2" | "p_o2" | "p_s" => 2.0e3,
            // Velocities are the model's; no contact, so no force to be noisy about
            // (f_std_n is 0 here).
            "omega1" | "omega2" | "fx" | "fy" => 0.0,
            // The tip is computed from the noisy angles: about l * 0.01 deg in each axis.
            "x" | "y" => {
                assert!(s > 1e-5 && s < 5e-4, "{name}: std {s} m");
                continue;
            }
            other => panic!("unexpected signal {other}"),
        };
        if want == 0.0 {
            assert!(di.iter().all(|&e| e == 0.0), "{name} must be exact");
        } else {
            assert!(m.abs() < tol_mean(want), "{name}: mean {m}");
            assert!(
                (s - want).abs() < tol_std(want),
                "{name}: std {s} vs {want}"
            );
        }
    }
    // The same seed gives the same noise; another seed other noise.
    let (_, again) = noise_samples(cfg.clone(), 100);
    assert!(again[0]
        .iter()
        .zip(&d[0])
        .all(|(a, b)| a.to_bits() == b.to_bits()));
    cfg.noise.seed = 43;
    let (_, other) = noise_samples(cfg, 100);
    assert!(other[0].iter().zip(&d[0]).any(|(a, b)| a != b));
}

#[test]
fn sensor_noise_parameters_are_settable_and_checked() {
    let mut arm = Arm::new(ArmConfig::default()).unwrap();
    arm.set_param("noise_theta", 0.02).unwrap();
    assert_eq!(arm.param("noise_theta").unwrap(), 0.02);
    let e = arm.set_param("noise_f", -1.0).unwrap_err().to_string();
    assert!(e.contains("noise_f") && e.contains(">= 0"), "{e}");
}
