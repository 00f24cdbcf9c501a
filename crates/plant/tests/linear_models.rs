//! Linear models against thesis-numbers.md's recomputed column, and numerical against
//! closed-form linearization.

use hydrac_plant::contact::ContactAxis;
use hydrac_plant::discretize::{ss_to_arx, tf_to_arx};
use hydrac_plant::linearize::{
    arm_mimo_closed, arm_mimo_numeric, arm_siso_closed, arm_siso_numeric, rig_closed, rig_numeric,
    ArmOperatingPoint, ArmOutput, Method, MimoForm, RigOperatingPoint, RigOutput,
};
use hydrac_plant::poly::Tf;
use hydrac_plant::{Arm, ArmConfig, Rig, RigConfig};

fn sig4(got: f64, want: f64) -> bool {
    // Four significant digits: relative difference below half a unit in the 4th digit.
    (got - want).abs() <= 5e-4 * want.abs()
}

fn assert_sig4(what: &str, got: &[f64], want: &[f64]) {
    assert_eq!(got.len(), want.len(), "{what}: {got:?} vs {want:?}");
    for (g, w) in got.iter().zip(want) {
        assert!(sig4(*g, *w), "{what}: got {got:?}, want {want:?}");
    }
}

fn case1() -> (Arm, ArmOperatingPoint) {
    let arm = Arm::new(ArmConfig::default()).unwrap();
    let op = ArmOperatingPoint::new(
        &arm,
        [60.0, -60.0],
        [None, None, Some(2.2689e6), Some(2.3020e6)],
        [0.0; 2],
    )
    .unwrap();
    (arm, op)
}

fn case2() -> (Arm, ArmOperatingPoint) {
    let mut cfg = ArmConfig {
        initial_theta_deg: [70.0, -100.0],
        ..ArmConfig::default()
    };
    let tip = [70f64.to_radians().cos() + (-30f64).to_radians().cos(), 0.0];
    cfg.contact_x = ContactAxis {
        enabled: true,
        wall_m: tip[0],
        side: 1.0,
        k_n_per_m: 5000.0,
        d_n_s_per_m: 80.0,
        m_kg: 0.0,
        attached: false,
    };
    let arm = Arm::new(cfg).unwrap();
    let op = ArmOperatingPoint::new(
        &arm,
        [70.0, -100.0],
        [None, None, Some(2.6962e6), Some(3.0140e6)],
        [0.0; 2],
    )
    .unwrap();
    (arm, op)
}

fn rel_coeffs(a: &Tf, b: &Tf) -> f64 {
    let (a, b) = (a.monic(), b.monic());
    assert_eq!(a.den.len(), b.den.len(), "{a:?} vs {b:?}");
    assert_eq!(a.num.len(), b.num.len(), "{a:?} vs {b:?}");
    let mut worst: f64 = 0.0;
    let scale_n = b.num.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (x, y) in a.num.iter().zip(&b.num) {
        worst = worst.max((x - y).abs() / scale_n);
    }
    for (x, y) in a.den.iter().zip(&b.den).skip(1) {
        worst = worst.max((x - y).abs() / y.abs().max(1e-300));
    }
    worst
}

#[test]
fn case1_position_model_matches_recomputed_column() {
    let (arm, op) = case1();
    let tf = arm_siso_closed(&arm, &op, 1, ArmOutput::Theta(1)).unwrap();
    println!("case1 closed {tf:?}");
    assert_sig4("den", &tf.den[..3], &[1.46667e-11, 3.94684e-10, 1.24909e-7]);
    assert_eq!(
        tf.den[3], 0.0,
        "the position model has a pole at the origin"
    );
    assert_sig4("num", &tf.num, &[2.61819e-4]);
    let arx = tf_to_arx(&tf, 1e-3).unwrap();
    println!("case1 arx {arx:?}");
    assert_sig4("a", &arx.a, &[-2.965052, 2.938502, -0.973449]);
    assert_sig4("b", &arx.b, &[0.0029540, 0.0117321, 0.0029146]);
}

#[test]
fn case2_force_model_matches_recomputed_column() {
    let (arm, op) = case2();
    let tf = arm_siso_closed(&arm, &op, 1, ArmOutput::Fx).unwrap();
    println!("case2 closed {tf:?}");
    let arx = tf_to_arx(&tf, 1e-3).unwrap();
    println!("case2 arx {arx:?}");
    assert_sig4("a", &arx.a, &[-2.935836, 2.886518, -0.950682]);
    assert_sig4("b", &arx.b, &[486.721, 31.412, -459.038]);
}

#[test]
fn numeric_siso_agrees_with_closed_forms() {
    for (arm, op, outs) in [
        (
            case1().0,
            case1().1,
            vec![ArmOutput::Theta(1), ArmOutput::Omega(1), ArmOutput::Y],
        ),
        (
            case2().0,
            case2().1,
            vec![ArmOutput::Fx, ArmOutput::Theta(1), ArmOutput::Omega(1)],
        ),
    ] {
        for out in outs {
            let closed = arm_siso_closed(&arm, &op, 1, out).unwrap();
            let (num, ss) = arm_siso_numeric(&arm, &op, 1, out, Method::Numeric).unwrap();
            let e = rel_coeffs(&num, &closed);
            println!(
                "{out:?}: coeff rel err {e:e}; closed {closed:?} numeric {:?}",
                num.monic()
            );
            assert!(e < 1e-6, "{out:?}: {e}");
            let a1 = tf_to_arx(&closed, 1e-3).unwrap();
            let a2 = ss_to_arx(&ss, 1e-3).unwrap();
            for (x, y) in a1.a.iter().zip(&a2.a) {
                assert!((x - y).abs() <= 1e-6 * y.abs(), "{a1:?} vs {a2:?}");
            }
        }
    }
}

const OMEGAS: [f64; 6] = [0.3, 3.0, 30.0, 90.0, 300.0, 3000.0];

#[test]
fn numeric_mimo_agrees_with_closed_forms() {
    let (arm, op) = case1();
    for form in [MimoForm::Angles, MimoForm::Position] {
        let c = arm_mimo_closed(&arm, &op, form).unwrap();
        let n = arm_mimo_numeric(&arm, &op, form.outputs(), Method::Numeric).unwrap();
        for o in 0..2 {
            for i in 0..2 {
                let e = n[o][i].max_rel_freq_diff(&c[o][i], &OMEGAS);
                println!(
                    "{form:?} [{o}][{i}] order {} freq rel err {e:e}",
                    c[o][i].den.len() - 1
                );
                assert!(e < 1e-6, "{form:?} [{o}][{i}]: {e}");
            }
        }
    }
    let mut cfg = ArmConfig {
        initial_theta_deg: [70.0, -100.0],
        ..ArmConfig::default()
    };
    let tip = [
        70f64.to_radians().cos() + (-30f64).to_radians().cos(),
        70f64.to_radians().sin() + (-30f64).to_radians().sin(),
    ];
    cfg.contact_x = ContactAxis {
        enabled: true,
        wall_m: tip[0],
        side: 1.0,
        k_n_per_m: 5000.0,
        d_n_s_per_m: 80.0,
        m_kg: 2.0,
        attached: false,
    };
    for (form, y_on) in [(MimoForm::Hybrid, false), (MimoForm::Force, true)] {
        cfg.contact_y = ContactAxis {
            enabled: y_on,
            wall_m: tip[1],
            side: 1.0,
            k_n_per_m: 8000.0,
            d_n_s_per_m: 40.0,
            m_kg: 1.0,
            attached: false,
        };
        let arm = Arm::new(cfg.clone()).unwrap();
        let op = ArmOperatingPoint::new(&arm, [70.0, -100.0], [None; 4], [2e-4, -1e-4]).unwrap();
        let c = arm_mimo_closed(&arm, &op, form).unwrap();
        let n = arm_mimo_numeric(&arm, &op, form.outputs(), Method::Numeric).unwrap();
        for o in 0..2 {
            for i in 0..2 {
                let e = n[o][i].max_rel_freq_diff(&c[o][i], &OMEGAS);
                println!(
                    "{form:?} [{o}][{i}] order {} freq rel err {e:e}",
                    c[o][i].den.len() - 1
                );
                assert!(e < 1e-6, "{form:?} [{o}][{i}]: {e}");
            }
        }
    }
}

#[test]
fn rig_numeric_agrees_with_closed_forms() {
    for cfg in [
        RigConfig::default(),
        RigConfig::with_load(),
        RigConfig::with_spring(3404.0),
        RigConfig::with_spring(6940.0),
    ] {
        let rig = Rig::new(cfg.clone()).unwrap();
        let op = RigOperatingPoint::new(&rig, cfg.initial_x_m, None).unwrap();
        let outs: &[RigOutput] = if cfg.spring.enabled {
            &[RigOutput::F, RigOutput::X]
        } else {
            &[RigOutput::X, RigOutput::V]
        };
        for &o in outs {
            let c = rig_closed(&rig, &op, o);
            let (n, _) = rig_numeric(&rig, &op, o, Method::Numeric).unwrap();
            let e = rel_coeffs(&n, &c);
            println!(
                "rig {o:?}: {e:e} {:?} arx {:?}",
                c.monic(),
                tf_to_arx(&c, 0.01).unwrap()
            );
            assert!(e < 1e-6, "rig {o:?}: {e}");
        }
    }
}
