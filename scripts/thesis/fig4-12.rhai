// Fig. 4-12: ramp tracking of link 2 by SISO adaptive GPC with the standard tuning (4-8),
// which the thesis says leaves no steady-state error (GPC's integral action). Fig. 4-22
// (fig4-22.rhai) is the same ramp under MVC. Start, link 1 and friction as fig4-2.rhai.

let arm = plant("arm");
arm.initial(#{theta1: 60.0, theta2: -60.0});
arm.set("payload_kg", 0.0);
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
// Beyond the thesis: a T-filter C = 1 + t_filter q^-1 (0 = none, the thesis' choice).
let t_filter = param("t_filter", 0.0);
let tf = if t_filter != 0.0 { [t_filter] } else { [] };
// Initial covariance P0 = p0 * I (not stated in the thesis; 1000 is our default) and the
// U-D regularization (3-22) d_i = min(c_i, d_i) with every c_i = dcap (no value in the
// thesis; 0 = off).
let p0 = param("p0", 1000.0);
let dcap = param("dcap", 0.0);
let model = #{na: 3, nb: 2, lambda_f: lambda_f, p0_diag: p0};
if dcap > 0.0 { model.d_cap = [dcap, dcap, dcap, dcap, dcap, dcap, dcap]; }
// The law is SISO GPC (3-8), run as a one-channel `mimo_gpc`: (3-12) with one output and
// one input is (3-8), and the control crate's tests show it equals the `gpc` kind step for
// step (the scripts were written when `gpc` still held on a b0 sign flip, which stalled
// the (4-8a) start; it no longer does). Model (4-4): na = 3, nb = 2, h.
let law = mimo_gpc(#{nu: nu, u_limits: [-0.005, 0.005], channels: [#{n1: n1, n2: n2, lambda_c: lambda_c,
    lambda_r: lambda_r, t_filter: tf, model: model}]});

// Fig. 4-11's ramp is given only as a picture; ours: a 10 deg step at 0.5 s for the model
// to learn on, then from 3 s a ramp at -5 deg/s for 6 s (-50 -> -80 deg), then a hold.
let sp = steps([[0.0, -60.0], [0.5, -50.0]]) + ramp(3.0, 0.0, 9.0, -30.0);
loop_siso("theta2", law, sp, #{input: "u2", scale: PI() / 180.0});
hold("u1", 0.0);

window("learning", 0.0, 2.9);
window("ramp", 5.0, 9.0);
window("hold", 9.0, 12.0);
record(["theta1", "theta2", "omega2", "p_i2", "p_o2"]);
