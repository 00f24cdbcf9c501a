// Fig. 5-23: fig5-15.rhai's environment changes (k_ex 5000 -> 20000 N/m at 4.5 s, d_ex
// 80 -> 20 N s/m at 8.5 s, 100 N held from 0.5 s) under adaptive MVC with law (5-8) and
// the thesis' tuning (5-9): lambda_r = 0.01, lambda_f = 0.99, model (5-2) from (5-9a).
// Everything else (link 1 locked, environment, start, estimator start, set-point) as
// fig5-15.rhai.
//
// Parameters beyond the thesis, all off or at the thesis' values by default: error_reject_n
// (the estimator skips samples whose prediction error exceeds it, in N; report entry
// best-fig5-23, where 50 N lies between the largest error before the change, below 3 N,
// and the three GPC samples straddling it, 272 to 538 N), t_stiffen_s and k_new_npm (the
// instant and the new stiffness of the change, for best-fig5-23's neighbourhood and the
// timing check in the fig5-23 text) and gate_band_m (the chapter-6 dead-band gate, only
// for the by-hand comparison in the fig5-23 text).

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

let lambda_r = param("lambda_r", 0.01);
let lambda_f = param("lambda_f", 0.99);
let p0 = param("p0", 1.0e7);
let dcap = param("dcap", p0);          // (3-22) caps c_i; 0 = off
let model = #{na: 3, nb: 2, lambda_f: lambda_f, p0_diag: p0};
if dcap > 0.0 { let caps = []; for i in 0..7 { caps.push(dcap); } model.d_cap = caps; }
// Beyond the thesis (0 = off, the thesis' estimator): a sample whose prediction error
// exceeds error_reject_n N is not used by the estimator (report entry best-fig5-23).
let error_reject_n = param("error_reject_n", 0.0);
if error_reject_n != 0.0 { model.error_reject = error_reject_n; }
let cfg = #{mode: #{kind: "force"}, u_limits: [-0.005, 0.005], lambda_r: lambda_r,
           model: model};
// Not used by the report (0 = off): estimation gated while |u| < gate_band_m, the
// chapter-6 dead-band gate, for the by-hand comparison in the fig5-23 text.
let gate_band_m = param("gate_band_m", 0.0);
if gate_band_m != 0.0 { cfg.gate_band = gate_band_m; }
let law = mvc(cfg);

// Set-point: 100 N from 0.5 s, held; the environment stiffens four-fold at 4.5 s
// (k_ex 5000 -> 20000 N/m) and its damping drops at 8.5 s (d_ex 80 -> 20 N s/m).
let sp = steps([[0.0, 0.0], [0.5, param("force_n", 100.0)]]);
loop_siso("fx", law, sp, #{input: "u2"});
hold("u1", 0.0);
// Link 1 "fixed at 70 deg" (5.1.1): locked rigidly, as (2-33) assumes (Delta theta1 = 0).
arm.set("lock1", param("lock1", 1.0));
// t_stiffen_s and k_new_npm vary the change for the neighbourhood of best-fig5-23.
let t_stiffen_s = param("t_stiffen_s", 4.5);
at(t_stiffen_s, set_plant("kx", param("k_new_npm", 20000.0)));
at(8.5, set_plant("dx", 20.0));

window("before", 2.5, 4.5);
window("stiffer", t_stiffen_s, 8.5);
window("jump", t_stiffen_s, t_stiffen_s + 0.1);
window("re-learning", t_stiffen_s + 0.1, t_stiffen_s + 1.0);
window("recovered", 5.5, 8.5);
window("less damped", 8.5, 11.0);
record(["theta1", "theta2", "x", "y", "fx", "p_i2", "p_o2"]);
