// Fig. 4-10: the line compliance of actuator 2 changes from 2.2e-12 to 4.4e-11 m^5/N at
// t = 4 s (20x softer: hydraulic natural frequency 92 -> 21 rad/s) and to 1.1e-14 m^5/N at
// t = 8 s (200x stiffer than nominal: 1305 rad/s), under SISO adaptive GPC (4-8).
// Fig. 4-21 (fig4-21.rhai) is the same scenario under MVC.
//
// Set-points, start, link 1, estimation gate and windows as fig4-9.rhai (its header gives
// the choices where the text is silent): identical 5 deg steps before (2 s), during (6 s)
// and after (10 s) the soft period, constant set-point over [4, 5.9) and [8, 9.9).
// `--set na=.. --set nb=..` (beyond the thesis; defaults 3 and 2, (4-4)) as fig4-9.rhai.
// With the thesis tuning the soft step's IAE / the one before and its overshoot were
// (3, 2) x10.75 / 41.2 %, (4, 3) x7.01 / 29.7 %, (5, 4) x5.80 / 17.9 %, (6, 5) x1.96 /
// 26.6 %: no order alone makes it as good as before (the soft line's slow real pole, 8.2
// rad/s, outlasts the 40-sample horizon).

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
// Beyond the thesis: `--set no_overshoot=1`, the no-overshoot constraint (as fig4-9.rhai).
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

at(4.0, set_plant("c2", param("c2_soft", 4.4e-11)));
at(8.0, set_plant("c2", param("c2_stiff", 1.1e-14)));

// GPC anticipates a set-point change N2 samples ahead, so the step windows start 0.1 s
// before their step (the arm's motion before the step is part of the step's error) and
// every window ends 0.1 s before the next change. "period 4 s" and "period 8 s" hold each
// change at rest and the two steps that follow it: the effect of a change shows mostly
// when the arm moves, so the GPC/MVC comparison is over these.
window("step unloaded", 1.9, 2.9);
window("change 4 s", 4.0, 5.9);
window("step soft", 5.9, 6.9);
window("change 8 s", 8.0, 9.9);
window("step stiff", 9.9, 10.9);
window("period 4 s", 4.0, 7.9);
window("period 8 s", 8.0, 11.9);
record(["theta1", "theta2", "omega2", "p_i2", "p_o2"]);
