// Figs. 5-2 / 5-3 (and, through --set, Table 5-2's Figs. 5-4 .. 5-9): SISO adaptive GPC
// of the contact force along x with link 2, starting with no model of the plant.
//
// Thesis settings used as given: Table 4-1 arm, T = 1 ms, link 1 fixed at 70 deg (locked
// rigidly, lock1 = 1, and its spool held at 0; (2-33) and (5-5) assume Delta theta1 = 0;
// --set lock1=0 leaves it held only by its compliant closed-centre cylinder, which adds
// link 1's mode to the force response), link 2 starting at -100 deg, environment m_ex = 0, d_ex = 80 N s/m, k_ex = 5000 N/m along x, spool limit
// +-5 mm, model (5-2) (na = 3, nb = 2, forcing term h) from (5-6a) a = 0, b0 = 1, h = 0,
// tuning (5-6b) N1 = 1, N2 = 60, Nu = 1, lambda_c = 1, lambda_r = 0.06, lambda_f = 0.99,
// and the U-D regularization (3-22) of the thesis' estimator.
//
// Choices where the text is silent (ours):
// - The environment is attached to the tip (contact_x = 2): (2-18) is a linear
//   mass-damper-spring law and the models (5-3)..(5-5) are derived from it; the text never
//   mentions the tip separating. With the one-sided contact (--set contact=1) a fast force
//   decrease can make the damper term pull, which a one-sided wall clips to 0 N.
// - Preload: none by default; the environment's rest surface is at the tip's starting x
//   (x = cos 70 + cos -30 = 1.20805 m). --set preload_n=F moves it F/k_ex into the start and
//   holds F until 0.5 s. The thesis' line pressures at the start (PI = 2.6962,
//   PO = 3.0140 MPa) would mean about 190 N in our plant's static balance, but its
//   position-control start (4-2) shows a similar excess (433 N of cylinder force, with no
//   contact), so they do not establish a preload.
// - Estimator start: P0 = 1e7 I (the thesis gives none; the b's of (5-5) are ~500 N per m
//   of spool, so P0 = 1000 makes them learn far too slowly), and the (3-22) caps
//   c_i = P0, so the covariance never grows beyond its start while a force is held
//   (lambda_f = 0.99 alone would grow it e^24-fold over a 2.4 s hold).
// - Set-points: 100 N at 0.5 s (learning), then 200 N at 3 s, 50 N at 5.5 s and 150 N at
//   8 s; --set force_scale=2.5 gives Fig. 5-4's 2.5 times larger set-points.
// - The loop sees newtons and metres of spool; the law is run as a one-channel mimo_gpc
//   for the reason given in fig4-2.rhai.

let arm = plant("arm");
arm.initial(#{theta1: 70.0, theta2: -100.0});
let coulomb_n = param("coulomb_n", 50.0);
arm.set("coulomb1", coulomb_n);
arm.set("coulomb2", coulomb_n);
arm.set("contact_x", param("contact", 2.0));
let k_ex = param("k_ex", 5000.0);
let preload_n = param("preload_n", 0.0);
arm.set("wall_x", param("wall_x", 1.20805 - preload_n / k_ex));
arm.set("kx", k_ex);
arm.set("dx", param("d_ex", 80.0));
arm.set("mx", 0.0);
sample_time(0.001);
duration(param("duration_s", 10.5));
seed(1);

let n1 = param("n1", 1);
let n2 = param("n2", 60);
let nu = param("nu", 1);
let lambda_c = param("lambda_c", 1.0);
let lambda_r = param("lambda_r", 0.06);
let lambda_f = param("lambda_f", 0.99);
let t_filter = param("t_filter", 0.0);
let tf = if t_filter != 0.0 { [t_filter] } else { [] };
let p0 = param("p0", 1.0e7);
let dcap = param("dcap", p0);          // (3-22) caps c_i; 0 = off
let model = #{na: 3, nb: 2, lambda_f: lambda_f, p0_diag: p0};
if dcap > 0.0 { let caps = []; for i in 0..7 { caps.push(dcap); } model.d_cap = caps; }
let law = mimo_gpc(#{nu: nu, u_limits: [-0.005, 0.005], channels: [#{n1: n1, n2: n2,
    lambda_c: lambda_c, lambda_r: lambda_r, t_filter: tf, model: model}]});

let k = param("force_scale", 1.0);
let sp = steps([[0.0, preload_n], [0.5, 100.0 * k], [3.0, 200.0 * k], [5.5, 50.0 * k], [8.0, 150.0 * k]]);
loop_siso("fx", law, sp, #{input: "u2"});
hold("u1", 0.0);
// Link 1 "fixed at 70 deg" (5.1.1): locked rigidly, as (2-33) assumes (Delta theta1 = 0).
arm.set("lock1", param("lock1", 1.0));

window("learning", 0.0, 2.9);
window("step 3 s", 3.0, 5.4);
window("step 5.5 s", 5.5, 7.9);
window("step 8 s", 8.0, 10.5);
record(["theta1", "theta2", "x", "y", "fx", "p_i2", "p_o2"]);
