// Fig. 5-15: robustness of the SISO GPC force loop of fig5-2.rhai (same start, model,
// tuning (5-6) and environment) to environment changes: k_ex 5000 -> 20000 N/m at 4.5 s
// and d_ex 80 -> 20 N s/m at 8.5 s, with the force set-point held at 100 N (ours; the
// text gives no value). Link 1 locked, the environment (attached, contact_x = 2), the
// start (no preload)
// and the estimator start (P0 = 1e7 I, (3-22) caps c_i = P0) are fig5-2.rhai's choices,
// for the reasons given there.

let arm = plant("arm");
arm.initial(#{theta1: 70.0, theta2: -100.0});
let coulomb_n = param("coulomb_n", 50.0);
arm.set("coulomb1", coulomb_n);
arm.set("coulomb2", coulomb_n);
arm.set("contact_x", param("contact", 2.0));
arm.set("wall_x", param("wall_x", 1.20805));
arm.set("kx", param("k_ex", 5000.0));
arm.set("dx", param("d_ex", 80.0));
arm.set("mx", 0.0);
sample_time(0.001);
duration(param("duration_s", 11.0));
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
// Beyond the thesis (0 = off, the thesis' law): the design keeps its last model while the
// estimate has a pole on or outside |z| = pole_radius_max (report entry best-fig5-23).
let pole_radius_max = param("pole_radius_max", 0.0);
let ch = #{n1: n1, n2: n2, lambda_c: lambda_c, lambda_r: lambda_r, t_filter: tf, model: model};
if pole_radius_max != 0.0 { ch.pole_radius_max = pole_radius_max; }
let law = mimo_gpc(#{nu: nu, u_limits: [-0.005, 0.005], channels: [ch]});

// Set-point: 100 N from 0.5 s, held; the environment stiffens four-fold at 4.5 s
// (k_ex 5000 -> 20000 N/m) and its damping drops at 8.5 s (d_ex 80 -> 20 N s/m).
let sp = steps([[0.0, 0.0], [0.5, param("force_n", 100.0)]]);
loop_siso("fx", law, sp, #{input: "u2"});
hold("u1", 0.0);
// Link 1 "fixed at 70 deg" (5.1.1): locked rigidly, as (2-33) assumes (Delta theta1 = 0).
arm.set("lock1", param("lock1", 1.0));
at(4.5, set_plant("kx", 20000.0));
at(8.5, set_plant("dx", 20.0));

window("before", 2.5, 4.5);
window("stiffer", 4.5, 8.5);
window("recovered", 5.5, 8.5);
window("less damped", 8.5, 11.0);
record(["theta1", "theta2", "x", "y", "fx", "p_i2", "p_o2"]);
