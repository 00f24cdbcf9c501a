//! Physics tests of the simulated arm and rig: equilibrium, energy conservation, step-size
//! convergence, the response to a spool step against (2-17), bad input, non-finite state.

use hydrac_plant::contact::ContactAxis;
use hydrac_plant::linearize::{arm_siso_closed, ArmOperatingPoint, ArmOutput};
use hydrac_plant::{preset, Arm, ArmConfig, Plant, PlantError, Rig, RigConfig};

fn run(arm: &mut Arm, u: impl Fn(f64) -> [f64; 2], t_end_s: f64, dt_s: f64) {
    let n = (t_end_s / dt_s).round() as usize;
    for _ in 0..n {
        let uu = u(arm.time_s());
        arm.advance(&uu, dt_s).unwrap();
    }
}

#[test]
fn arm_at_rest_with_equilibrium_pressures_does_not_move() {
    for theta in [
        [60.0, -60.0],
        [70.0, -100.0],
        [100.0, -90.0],
        [40.0, -120.0],
    ] {
        let mut arm = Arm::new(ArmConfig {
            initial_theta_deg: theta,
            ..ArmConfig::default()
        })
        .unwrap();
        let x0 = arm.state();
        run(&mut arm, |_| [0.0, 0.0], 2.0, 1e-3);
        let x = arm.state();
        for j in 0..2 {
            // Tolerance: 1e-9 rad of drift and 1e-9 rad/s of speed after 2 s.
            assert!(
                (x[j] - x0[j]).abs() < 1e-9,
                "{theta:?}: theta{} drifted {}",
                j + 1,
                x[j] - x0[j]
            );
            assert!(
                x[2 + j].abs() < 1e-9,
                "{theta:?}: omega{} = {}",
                j + 1,
                x[2 + j]
            );
        }
        for k in 4..8 {
            assert!(
                (x[k] - x0[k]).abs() < 1e-3,
                "{theta:?}: pressure {k} moved by {} Pa",
                x[k] - x0[k]
            );
        }
    }
}

#[test]
fn free_frictionless_arm_conserves_energy() {
    let cfg = ArmConfig {
        hydraulics_connected: false,
        enforce_joint_limits: false,
        initial_theta_deg: [60.0, -60.0],
        initial_omega_deg_s: [30.0, -50.0],
        initial_pressures_pa: Some([0.0; 4]),
        substeps: Some(10),
        ..ArmConfig::default()
    };
    let mut arm = Arm::new(cfg).unwrap();
    let e0 = arm.mechanical_energy();
    let k = arm.coefficients();
    let scale = k.k4 + k.k5 + k.k6; // potential energy swing scale, J
    let mut worst: f64 = 0.0;
    let mut swing: f64 = 0.0;
    for _ in 0..2000 {
        arm.advance(&[0.0, 0.0], 1e-3).unwrap();
        worst = worst.max((arm.mechanical_energy() - e0).abs());
        swing = swing.max((arm.state()[1] - (-60f64).to_radians()).abs());
    }
    println!("energy drift {worst:e} J of scale {scale} J; theta2 swing {swing} rad");
    assert!(swing > 0.5, "the arm should really swing");
    // RK4 with h = 0.1 ms: the energy error is integration error only, < 1e-9 of the scale.
    assert!(worst < 1e-9 * scale, "energy drift {worst} J");
}

fn trajectory(substeps: Option<u32>) -> Vec<[f64; 8]> {
    let cfg = ArmConfig {
        substeps,
        ..ArmConfig::default()
    };
    let mut arm = Arm::new(cfg).unwrap();
    let mut out = Vec::new();
    for k in 0..2000 {
        let t = k as f64 * 1e-3;
        // Both valves driven, the joints kept clear of their stops and the pressures clear
        // of their limits (both are non-smooth projections).
        let u = [
            -1e-4 * (3.0 * t).sin(),
            1e-4 * (std::f64::consts::PI * t).sin() + if t > 1.0 { 5e-5 } else { 0.0 },
        ];
        arm.advance(&u, 1e-3).unwrap();
        out.push(arm.state());
    }
    out
}

#[test]
fn halving_the_substep_barely_changes_a_two_second_trajectory() {
    let arm = Arm::new(ArmConfig::default()).unwrap();
    let n = arm.substeps(1e-3);
    let a = trajectory(Some(n));
    let b = trajectory(Some(2 * n));
    let mut dth: f64 = 0.0;
    let mut dp: f64 = 0.0;
    for (x, y) in a.iter().zip(&b) {
        dth = dth.max((x[0] - y[0]).abs()).max((x[1] - y[1]).abs());
        for k in 4..8 {
            dp = dp.max((x[k] - y[k]).abs());
        }
    }
    let travel = (a[1999][1] - a[0][1]).abs();
    println!("auto sub-steps {n}; max angle difference {dth:e} rad over a travel of {travel} rad; max pressure difference {dp:e} Pa");
    // Stated tolerance over 2 s: 1e-8 rad and 1 Pa (measured: about 2e-10 rad and 0.02 Pa;
    // RK4 converges at fourth order here). Trajectories that reach the pressure limits
    // converge at first order only, because of the projection onto [P_r, P_s].
    assert!(travel > 0.02, "travel {travel}");
    assert!(dth < 1e-8, "angle difference {dth}");
    assert!(dp < 1.0, "pressure difference {dp}");
}

#[test]
fn stiff_compliance_gets_more_substeps() {
    let mut arm = Arm::new(ArmConfig::default()).unwrap();
    let n0 = arm.substeps(1e-3);
    arm.set_param("c2", 1.1e-14).unwrap();
    let n1 = arm.substeps(1e-3);
    let (omega, _) = arm.fastest_mode_estimate();
    println!("sub-steps {n0} -> {n1}, omega_max {omega}");
    assert!(
        omega > 1300.0,
        "C = 1.1e-14 must be seen as a ~1300+ rad/s mode, got {omega}"
    );
    assert!(n1 >= 5 * n0);
    run(
        &mut arm,
        |t| [0.0, if t > 0.05 { 1e-3 } else { 0.0 }],
        0.5,
        1e-3,
    );
}

#[test]
fn spool_step_accelerates_the_right_way_and_reaches_the_2_17_velocity() {
    let mut cfg = ArmConfig::default();
    cfg.actuators[1].cylinder.coulomb_n = 0.0;
    let mut arm = Arm::new(cfg).unwrap();
    let op = ArmOperatingPoint::new(&arm, [60.0, -60.0], [None; 4], [0.0; 2]).unwrap();
    let tf = arm_siso_closed(&arm, &op, 1, ArmOutput::Omega(1)).unwrap();
    let u = 1e-5;
    let omega_dc = tf.dc_gain() * u;
    arm.advance(&[0.0, u], 1e-3).unwrap();
    let w1 = arm.state()[3];
    arm.advance(&[0.0, u], 1e-3).unwrap();
    let w2 = arm.state()[3];
    assert!(
        w1 > 0.0 && w2 > w1,
        "positive spool must accelerate joint 2 positively: {w1}, {w2}"
    );
    let mut mean = 0.0;
    for k in 2..500 {
        arm.advance(&[0.0, u], 1e-3).unwrap();
        if k >= 450 {
            mean += arm.state()[3] / 50.0;
        }
    }
    let rel = (mean - omega_dc) / omega_dc;
    println!(
        "quasi-steady omega2 {mean} rad/s vs (2-17) DC gain x u = {omega_dc} rad/s ({:.3} %)",
        rel * 100.0
    );
    assert!(rel.abs() < 0.02, "relative difference {rel}");
}

#[test]
fn arm_contact_pushes_but_never_pulls() {
    let mut cfg = ArmConfig {
        initial_theta_deg: [70.0, -100.0],
        ..ArmConfig::default()
    };
    let tip_x = 70f64.to_radians().cos() + (-30f64).to_radians().cos();
    cfg.contact_x = ContactAxis {
        enabled: true,
        wall_m: tip_x,
        side: 1.0,
        k_n_per_m: 5000.0,
        d_n_s_per_m: 80.0,
        m_kg: 0.0,
        attached: false,
    };
    let mut arm = Arm::new(cfg).unwrap();
    let ix = arm.signal_index("fx").unwrap();
    let mut y = vec![0.0; arm.signal_names().len()];
    let mut max_f: f64 = 0.0;
    for k in 0..600 {
        let u2 = if k < 300 { 1e-4 } else { -1e-3 };
        arm.advance(&[0.0, u2], 1e-3).unwrap();
        arm.measure(&mut y);
        assert!(y[ix] >= 0.0, "contact force pulls: {}", y[ix]);
        max_f = max_f.max(y[ix]);
    }
    assert!(
        max_f > 10.0,
        "pushing into the wall must build force, got {max_f}"
    );
    assert_eq!(
        y[ix], 0.0,
        "after retracting the tip must have left the wall"
    );
}

#[test]
fn attached_environment_pulls_with_the_linear_2_18_force() {
    let mut arm = Arm::new(ArmConfig {
        initial_theta_deg: [70.0, -100.0],
        ..ArmConfig::default()
    })
    .unwrap();
    let tip_x = 70f64.to_radians().cos() + (-30f64).to_radians().cos();
    for (name, v) in [
        ("contact_x", 2.0),
        ("wall_x", tip_x),
        ("kx", 5000.0),
        ("dx", 80.0),
        ("mx", 0.0),
        ("lock1", 1.0),
    ] {
        arm.set_param(name, v).unwrap();
    }
    assert_eq!(arm.param("contact_x").unwrap(), 2.0);
    assert!(arm.set_param("contact_x", 3.0).is_err());
    let names = arm.signal_names().to_vec();
    let at = |n: &str| names.iter().position(|s| *s == n).unwrap();
    let (ix, ifx, it1, it2, iw2) = (at("x"), at("fx"), at("theta1"), at("theta2"), at("omega2"));
    let mut y = vec![0.0; names.len()];
    let mut min_f: f64 = 0.0;
    for k in 0..400 {
        let u2 = if k < 100 { 1e-4 } else { -1e-3 };
        arm.advance(&[0.0, u2], 1e-3).unwrap();
        arm.measure(&mut y);
        // (2-18) with m_e = 0 by hand: k (x - wall) + d x', x' = -l2 sin(th1 + th2) w2
        // (link 1 locked, l2 = 1 m).
        let xdot = -(y[it1] + y[it2]).to_radians().sin() * y[iw2].to_radians();
        let want = 5000.0 * (y[ix] - tip_x) + 80.0 * xdot;
        assert!(
            (y[ifx] - want).abs() <= 1e-9 * want.abs().max(1.0),
            "fx {} vs k delta + d delta' = {want}",
            y[ifx]
        );
        min_f = min_f.min(y[ifx]);
    }
    assert!(
        min_f < -10.0,
        "retracting must pull on an attached environment, min {min_f}"
    );
    assert!(
        y[ix] < tip_x,
        "the tip must have retracted past the rest surface"
    );
}

#[test]
fn rig_holds_still_and_respects_the_dead_band() {
    for cfg in [
        RigConfig::default(),
        RigConfig::with_load(),
        RigConfig::with_spring(6940.0),
    ] {
        let mut rig = Rig::new(cfg).unwrap();
        let x0 = rig.state()[0];
        for _ in 0..200 {
            rig.advance(&[0.35], 0.01).unwrap();
        }
        assert!(
            (rig.state()[0] - x0).abs() < 1e-9,
            "inside the dead-band the piston must stay"
        );
        for _ in 0..50 {
            rig.advance(&[1.0], 0.01).unwrap();
        }
        assert!(rig.state()[0] > x0 + 1e-3, "1 V must extend the piston");
    }
}

#[test]
fn rig_noise_is_seeded() {
    let mut cfg = RigConfig::default();
    cfg.noise.x_std_m = 1e-4;
    cfg.noise.f_std_n = 0.5;
    let mut a = Rig::new(cfg.clone()).unwrap();
    let mut b = Rig::new(cfg).unwrap();
    let (mut ya, mut yb) = ([0.0; 6], [0.0; 6]);
    let mut differs = false;
    for _ in 0..10 {
        a.advance(&[0.8], 0.01).unwrap();
        b.advance(&[0.8], 0.01).unwrap();
        a.measure(&mut ya);
        b.measure(&mut yb);
        assert_eq!(ya, yb);
        differs |= (ya[0] - a.state()[0]).abs() > 0.0;
    }
    assert!(differs, "noise must actually be added");
}

#[test]
fn bad_input_gives_named_errors() {
    let e = preset("crane").err().unwrap();
    assert!(matches!(&e, PlantError::UnknownName { name, .. } if name == "crane"));
    assert!(e.to_string().contains("arm, rig"), "{e}");
    let e = Arm::new(ArmConfig {
        initial_theta_deg: [30.0, -60.0],
        ..ArmConfig::default()
    })
    .unwrap_err();
    assert!(
        e.to_string().contains("theta1 = 30") && e.to_string().contains("[33.26, 115.6]"),
        "{e}"
    );
    let e = Arm::new(ArmConfig {
        initial_theta_deg: [60.0, -20.0],
        ..ArmConfig::default()
    })
    .unwrap_err();
    assert!(
        e.to_string().contains("theta2 = -20") && e.to_string().contains("[-125, -35]"),
        "{e}"
    );
    let mut cfg = ArmConfig::default();
    cfg.actuators[1].cylinder.compliance_m5_per_n = -1.0;
    assert!(
        matches!(Arm::new(cfg).unwrap_err(), PlantError::OutOfRange { name, .. } if name == "c2")
    );
    let mut arm = Arm::new(ArmConfig::default()).unwrap();
    assert!(matches!(
        arm.set_param("payload_kg", f64::NAN),
        Err(PlantError::OutOfRange { .. })
    ));
    assert!(matches!(
        arm.set_param("payload_kg", -40.0),
        Err(PlantError::OutOfRange { .. })
    ));
    let e = arm.set_param("paylod_kg", 40.0).unwrap_err();
    assert!(
        e.to_string().contains("payload_kg"),
        "the error must list valid names: {e}"
    );
    assert!(matches!(
        arm.advance(&[0.0], 1e-3),
        Err(PlantError::Dimension {
            expected: 2,
            got: 1,
            ..
        })
    ));
    assert!(matches!(
        arm.advance(&[0.0, 0.0], f64::NAN),
        Err(PlantError::OutOfRange { .. })
    ));
    arm.set_param("payload_kg", 40.0).unwrap();
    assert_eq!(arm.param("payload_kg").unwrap(), 40.0);
    let mut rig = Rig::new(RigConfig::default()).unwrap();
    assert!(rig.set_param("dead_band_v", -0.1).is_err());
    assert!(rig.set_param("k_env", f64::INFINITY).is_err());
    assert!(rig.set_param("dead_band_v", 0.0).is_ok());
}

#[test]
fn non_finite_state_is_reported_not_returned() {
    let mut arm = Arm::new(ArmConfig::default()).unwrap();
    let mut x = arm.state();
    x[2] = 1e200; // omega1: the Coriolis terms overflow
    arm.set_state(x).unwrap();
    match arm.advance(&[0.0, 0.0], 1e-3) {
        Err(PlantError::NonFinite {
            variable, time_s, ..
        }) => {
            assert!(ARM_VARS.contains(&variable));
            assert!(time_s > 0.0 && time_s <= 1e-3);
        }
        other => panic!("expected NonFinite, got {other:?}"),
    }
    assert!(
        arm.state().iter().all(|v| v.is_finite()),
        "the state must stay finite"
    );
}

const ARM_VARS: [&str; 8] = hydrac_plant::arm::ARM_STATE_NAMES;

#[test]
fn a_locked_joint_stays_put_while_the_other_moves_and_unlocking_frees_it() {
    let mut arm = preset("arm").unwrap();
    arm.set_param("lock1", 1.0).unwrap();
    assert_eq!(arm.param("lock1").unwrap(), 1.0);
    let i1 = arm.signal_index("theta1").unwrap();
    let i2 = arm.signal_index("theta2").unwrap();
    let mut y = vec![0.0; arm.signal_names().len()];
    arm.measure(&mut y);
    let (th1_0, th2_0) = (y[i1], y[i2]);
    // Drive joint 1's valve too: a locked joint must not move whatever its valve does.
    for _ in 0..300 {
        arm.advance(&[1e-3, 2e-4], 1e-3).unwrap();
    }
    arm.measure(&mut y);
    // Exactly zero: the locked joint's velocity and acceleration are identically zero.
    assert_eq!(y[i1], th1_0, "locked theta1 moved");
    assert!(
        (y[i2] - th2_0).abs() > 1.0,
        "theta2 should move under a 0.2 mm spool for 0.3 s, moved {} deg",
        y[i2] - th2_0
    );
    arm.set_param("lock1", 0.0).unwrap();
    for _ in 0..100 {
        arm.advance(&[1e-3, 0.0], 1e-3).unwrap();
    }
    arm.measure(&mut y);
    assert!((y[i1] - th1_0).abs() > 0.1, "unlocked theta1 did not move");
    let err = arm.set_param("lock2", 0.5).unwrap_err();
    assert!(err.to_string().contains("0 (free) or 1 (locked)"), "{err}");
}

/// Force signal of a plant (N), read through its measurement vector.
fn measured(p: &mut dyn Plant, name: &str) -> f64 {
    let mut out = vec![0.0; p.signal_names().len()];
    p.measure(&mut out);
    out[p.signal_index(name).unwrap()]
}

/// Largest |f − f0| over `t_s` seconds with the valve at null (1 ms samples).
fn drift_at_null(p: &mut dyn Plant, signal: &str, t_s: f64) -> f64 {
    let f0 = measured(p, signal);
    let u = vec![0.0; p.input_names().len()];
    let mut worst: f64 = 0.0;
    for _ in 0..(t_s / 1e-3).round() as usize {
        p.advance(&u, 1e-3).unwrap();
        worst = worst.max((measured(p, signal) - f0).abs());
    }
    worst
}

#[test]
fn rig_settle_start_rests_under_parameters_set_before_the_run() {
    // Built on the 3404 N/m preset, 40 N into a 6940 N/m spring once k_env is set: the
    // construction's pressures hold 3404 * 40 / 6940 = 19.6 N, not the 40 N the spring
    // pushes with, until settle_start re-derives them.
    let cfg = RigConfig {
        initial_x_m: 0.15 + 40.0 / 6940.0,
        ..RigConfig::with_spring(3404.0)
    };
    let mut stale = Rig::new(cfg.clone()).unwrap();
    stale.set_param("k_env", 6940.0).unwrap();
    let mut settled = stale.clone();
    settled.settle_start().unwrap();
    assert!((measured(&mut settled, "f") - 40.0).abs() < 1e-9);
    // Without it the piston is pushed back: the force falls by newtons.
    let moved = drift_at_null(&mut stale, "f", 0.5);
    assert!(
        moved > 5.0,
        "the stale start moved the force only {moved} N"
    );
    // With it the rig rests: under 1e-6 N of drift over 2 s at null.
    let rest = drift_at_null(&mut settled, "f", 2.0);
    assert!(rest < 1e-6, "the settled start drifted {rest} N");
    // Only before the first sample.
    let err = settled.settle_start().unwrap_err();
    assert!(matches!(err, PlantError::OutOfRange { .. }), "{err}");
}

#[test]
fn arm_settle_start_holds_a_wall_preload_set_before_the_run() {
    // Fig. 5-2's pose; the wall, set after construction, 20 mm behind the tip at 5000 N/m:
    // 100 N of preload that the construction's pressures (no contact) do not hold.
    let mut stale = Arm::new(ArmConfig {
        initial_theta_deg: [70.0, -100.0],
        ..ArmConfig::default()
    })
    .unwrap();
    stale.set_param("lock1", 1.0).unwrap();
    let x_tip = measured(&mut stale, "x");
    for (n, v) in [
        ("contact_x", 2.0),
        ("kx", 5000.0),
        ("dx", 80.0),
        ("wall_x", x_tip - 0.02),
    ] {
        stale.set_param(n, v).unwrap();
    }
    let mut settled = stale.clone();
    settled.settle_start().unwrap();
    assert!((measured(&mut settled, "fx") - 100.0).abs() < 1e-6);
    // Without it the closed valve's oil columns take up the unbalanced load: the tip
    // yields and the force drops by newtons (2.4 N measured) before the columns hold it.
    let moved = drift_at_null(&mut stale, "fx", 0.2);
    assert!(moved > 1.0, "the stale start moved fx only {moved} N");
    // The settled arm holds the preload: under 1e-5 N of drift over 1 s at null.
    let rest = drift_at_null(&mut settled, "fx", 1.0);
    assert!(rest < 1e-5, "the settled start drifted {rest} N");
}
