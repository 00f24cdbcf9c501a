// Fig. 4-9: a 40 kg payload appears at the tip at t = 4 s and goes at t = 8 s while link 2
// is under SISO adaptive GPC with the standard tuning (4-8). Fig. 4-20 (fig4-20.rhai) is
// the same scenario under MVC.
//
// Thesis settings used as given: as fig4-2.rhai (Table 4-1, T = 1 ms, 60/-60 deg start,
// (4-8a) start of the model, (4-8b) tuning), payload 0 -> 40 -> 0 kg at 4 s and 8 s.
//
// Choices where the text is silent (ours):
// - Set-point: 5 deg learning steps at 0.5, 1.0 and 1.5 s, so that the step before the
//   load already has a learnt model, then identical 5 deg steps (-65 -> -60 deg) before
//   the load (at 2 s), with the load (at 6 s) and after it (at 10 s), so "the response
//   with 40 kg is as good as without" compares like with like. The set-point is constant
//   over [4, 5.9) and [8, 9.9): the IAE there is the rejection of the load change itself.
// - Why 5 deg and not 15 deg (the first version): on 15 deg steps the spool sits at its
//   +-5 mm limit and the valve's flow limit sets the speed (fig4-9-slew.rhai: 317.2 deg/s
//   unloaded, 209.6 deg/s with 40 kg), so no controller can give the loaded 15 deg step the
//   unloaded IAE; the thesis' "as good as" is about the law, not the valve. On 5 deg steps
//   GPC's peak speeds (115 deg/s, 98 with the load) are under half the loaded flow
//   limit. The 15 deg runs stay in the report (`--set step_deg=15`).
// - The estimation gate below (0.02 mm) and the step windows that start 0.1 s early.
// - Link 1 gets no control effort (spool held at 0), friction as fig4-2.rhai.
// - `--set no_overshoot=1` (beyond the thesis, for hydrac's best-* entries; 0, the default,
//   is the thesis law): the same law run as the `gpc` kind (SISO GPC (3-8); it equals the
//   one-channel mimo_gpc step for step) with the constraint `y_no_overshoot`: no predicted
//   angle over N1..N2 may pass the set-point beyond its last change, within
//   `no_overshoot_margin_deg` (room for sensor noise). The bound moves with the set-point
//   (crates/control/src/gpc/qp.rs): Fig. 4-2's "no overshoot" made a constraint.
// - `--set na=.. --set nb=..` (beyond the thesis; 3 and 2, the defaults, are (4-4)): the
//   model's orders. The plant link 2 sees is fifth order with a lightly damped mode (57 rad/s
//   ζ 0.11 unloaded, 26 rad/s ζ 0.06 with 40 kg), which (4-4) cannot hold. Measured with the
//   thesis tuning (5 deg steps, IAE of the loaded step / the one before, its overshoot):
//   (3, 2) x2.26 / 0.50 %, (4, 3) x1.62 / 4.79 %, (5, 4) x1.17 / 0.54 %, (6, 5) x1.35 /
//   6.92 %; the report's fig4-9 runs them. hydrac's best-fig4-9/10 setting uses (6, 5).

let arm = plant("arm");
arm.initial(#{theta1: 60.0, theta2: -60.0});
arm.set("payload_kg", 0.0);
// Link 1: no control effort, its closed-centre valve locks the cylinder hydraulically
// (lock1 = 0, the thesis' "no control effort on link 1"). With the joint held rigidly
// instead (`--set lock1=1`) GPC's step with the change is worse still (IAE x55 and 89 %
// overshoot with 40 kg, x5.7 and 37 % with the soft line, measured on the 5 deg steps).
arm.set("lock1", param("lock1", 0));
let coulomb_n = param("coulomb_n", 50.0);
arm.set("coulomb1", coulomb_n);
arm.set("coulomb2", coulomb_n);
sample_time(0.001);
duration(param("duration_s", 12.0));
seed(1);

let n1 = param("n1", 1);
let n2 = param("n2", 40);
let nu = param("nu", 1);
let lambda_c = param("lambda_c", 1000.0);
let lambda_r = param("lambda_r", 0.4);
let lambda_f = param("lambda_f", 0.99);
let t_filter = param("t_filter", 0.0);
let tf = if t_filter != 0.0 { [t_filter] } else { [] };
// Initial covariance P0 = p0 * I (not stated in the thesis; 1000 is our default) and the
// U-D regularization (3-22) d_i = min(c_i, d_i) with every c_i = dcap (no value in the
// thesis; 0 = off). Tried on these changes (before the gate): dcap = 100 or 1000 keeps
// the estimator from re-learning fast enough (the loaded step overshot 6 .. 37 %, and with
// dcap = 1000 the soft-line run ran away, errors of 60 deg), so the caps stay off.
let p0 = param("p0", 1000.0);
let dcap = param("dcap", 0.0);
// Model order (4-4): na = 3, nb = 2 (the thesis); `--set na=.. --set nb=..` for the
// model-order runs (see the header). The regressor holds na + (nb + 1) + 1 (h) entries.
let na = param("na", 3);
let nb = param("nb", 2);
let model = #{na: na, nb: nb, lambda_f: lambda_f, p0_diag: p0};
if dcap > 0.0 {
    let caps = [];
    for i in 0..(na + nb + 2) { caps.push(dcap); }
    model.d_cap = caps;
}
// The law is SISO GPC (3-8), run as a one-channel `mimo_gpc`: (3-12) with one output and
// one input is (3-8), and the control crate's tests show it equals the `gpc` kind step for
// step (the scripts were written when `gpc` still held on a b0 sign flip, which stalled
// the (4-8a) start; it no longer does). Model (4-4) by default: na = 3, nb = 2, h.
// Estimation gate (ours, the thesis has none): the estimator is off for a sample whenever
// the last command lay inside |u| < gate_band = 0.02 mm (0.4 % of the spool range). At rest
// the data say nothing about the model, and λf alone lets the estimate drift there
// (measured without the gate, 15 deg steps: the estimated joint resonance went from 86 to 56 rad/s and
// the velocity gain fell to a fifth in the 1.9 s at rest after the payload change, before
// any step; with the soft line the estimate became unstable at rest). 0 = no gate.
let gate_band = param("gate_band", 0.00002);
let gate = if gate_band > 0.0 { gate_band } else { () };
// Beyond the thesis: the no-overshoot constraint (see the header).
let no_overshoot = param("no_overshoot", 0) != 0;
let margin = param("no_overshoot_margin_deg", 0.0) * PI() / 180.0;
// The constraint horizon: the bound covers t+1 .. t+no_overshoot_n2 (0 = up to N2).
let nc = param("no_overshoot_n2", 0);
let nc = if nc > 0 { nc } else { () };
let law = if no_overshoot {
    gpc(#{n1: n1, n2: n2, nu: nu, lambda_c: lambda_c, lambda_r: lambda_r, t_filter: tf,
        u_limits: [-0.005, 0.005], gate_band: gate, model: model,
        constraints: #{y_no_overshoot: true, y_no_overshoot_margin: margin, y_no_overshoot_n2: nc}})
} else {
    mimo_gpc(#{nu: nu, u_limits: [-0.005, 0.005], gate_band: gate, channels: [#{n1: n1, n2: n2, lambda_c: lambda_c,
        lambda_r: lambda_r, t_filter: tf, model: model}]})
};

// Learning steps until 2 s, then the same step before, with and after the change (see the
// header); step_deg = 15 gives the saturating steps of the first version of this script.
let lo = -60.0 - param("step_deg", 5.0);
let sp = steps([[0.0, -60.0], [0.5, lo], [1.0, -60.0], [1.5, lo], [2.0, -60.0], [3.0, lo],
                [6.0, -60.0], [7.0, lo], [10.0, -60.0], [11.0, lo]]);
loop_siso("theta2", law, sp, #{input: "u2", scale: PI() / 180.0});
hold("u1", 0.0);

let load_kg = param("load_kg", 40.0);
at(4.0, set_plant("payload_kg", load_kg));
at(8.0, set_plant("payload_kg", 0.0));

// GPC anticipates a set-point change N2 samples ahead, so the step windows start 0.1 s
// before their step (the arm's motion before the step is part of the step's error) and
// every window ends 0.1 s before the next change. "period 4 s" and "period 8 s" hold each
// change at rest and the two steps that follow it: the effect of a change shows mostly
// when the arm moves, so the GPC/MVC comparison is over these.
window("step unloaded", 1.9, 2.9);
window("change 4 s", 4.0, 5.9);
window("step loaded", 5.9, 6.9);
window("change 8 s", 8.0, 9.9);
window("step after", 9.9, 10.9);
window("period 4 s", 4.0, 7.9);
window("period 8 s", 8.0, 11.9);
record(["theta1", "theta2", "omega2", "p_i2", "p_o2"]);
