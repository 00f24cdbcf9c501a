//! `Arm::measure` reports the contact forces of `Arm::derivative_and_forces` exactly, with
//! and without contact (without contact it skips the derivative evaluation).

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
