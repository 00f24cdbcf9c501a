// Figs. 5-10 / 5-11: SISO adaptive GPC following a force ramp, with fig5-2.rhai's plant,
// model, estimator and tuning (5-6) (see its header for the thesis' settings and our
// choices: link 1 locked, the environment attached, no preload, P0 = 1e7 I with the
// (3-22) caps). The ramp is ours: the text describes it only in words.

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
duration(param("duration_s", 9.0));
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

// Ramp (ours; the text gives none): 100 N from 0.5 s (learning), then up at 25 N/s to
// 200 N over [3, 7] s, held to 9 s.
let sp = steps([[0.0, preload_n], [0.5, 100.0]]) + ramp(3.0, 0.0, 7.0, 100.0);
loop_siso("fx", law, sp, #{input: "u2"});
hold("u1", 0.0);
// Link 1 "fixed at 70 deg" (5.1.1): locked rigidly, as (2-33) assumes (Delta theta1 = 0).
arm.set("lock1", param("lock1", 1.0));

window("learning", 0.0, 2.9);
window("ramp", 4.0, 7.0);
// The ramp before its end: GPC previews the set-point N2 samples ahead and levels off
// before 7 s, its answer to the ramp's end, not an error in following it; the last 0.1 s
// are left out of the steady-state ramp error (fig4-9.rhai starts its windows 0.1 s early
// for the same preview).
window("ramp steady", 4.0, 6.9);
window("hold", 7.0, 9.0);
record(["theta1", "theta2", "x", "y", "fx", "p_i2", "p_o2"]);
