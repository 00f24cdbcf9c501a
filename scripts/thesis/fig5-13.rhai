// Figs. 5-10 / 5-13: SISO adaptive GPC following a cosine force set-point, with
// fig5-11.rhai's plant, model, estimator and tuning (5-6) (see fig5-2.rhai's header for the
// thesis' settings and our choices). The cosine is ours: the text describes it only in
// words.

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
let law = mimo_gpc(#{nu: nu, u_limits: [-0.005, 0.005], channels: [#{n1: n1, n2: n2,
    lambda_c: lambda_c, lambda_r: lambda_r, t_filter: tf, model: model}]});

// Cosine (ours; the text gives none): 100 N from 0.5 s (learning), then from 3 s
// 150 - 50 cos(2 pi (t - 3) / 4) N, a 100 N peak-to-peak swing of period 4 s, to 11 s.
let sp = traj_fn(|t| if t < 0.5 { preload_n } else if t < 3.0 { 100.0 }
                     else { 150.0 - 50.0 * (2.0 * PI() * (t - 3.0) / 4.0).cos() });
loop_siso("fx", law, sp, #{input: "u2"});
hold("u1", 0.0);
// Link 1 "fixed at 70 deg" (5.1.1): locked rigidly, as (2-33) assumes (Delta theta1 = 0).
arm.set("lock1", param("lock1", 1.0));

window("learning", 0.0, 2.9);
window("cosine", 5.0, 11.0);
record(["theta1", "theta2", "x", "y", "fx", "p_i2", "p_o2"]);
