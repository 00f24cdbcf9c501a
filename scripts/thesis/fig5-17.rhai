// Fig. 5-17: fig5-2.rhai's force steps under adaptive MVC with law (5-8) on link 2.
// (Fig. 5-18, the same with 2.5 times larger set-points, is fig5-18.rhai.)
//
// Thesis settings used as given: the start, arm, environment and spool limit of
// fig5-2.rhai; model (5-2) (na = 3, nb = 2, forcing term h) from (5-9a) a = 0, b0 = 1,
// h = 0; tuning (5-9b) lambda_r = 0.01, lambda_f = 0.99. (5-8) is implemented with its
// sign misprint fixed (the control crate's mvc.rs: + a3 f(t-2)).
//
// Choices where the text is silent (ours): link 1 locked, the attached environment, no preload, the
// estimator start P0 = 1e7 I with the (3-22) caps c_i = P0 and the set-points, all as
// fig5-2.rhai, so the two laws see the same plant and the same estimator.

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

let lambda_r = param("lambda_r", 0.01);
let lambda_f = param("lambda_f", 0.99);
let p0 = param("p0", 1.0e7);
let dcap = param("dcap", p0);          // (3-22) caps c_i; 0 = off
let model = #{na: 3, nb: 2, lambda_f: lambda_f, p0_diag: p0};
if dcap > 0.0 { let caps = []; for i in 0..7 { caps.push(dcap); } model.d_cap = caps; }
let law = mvc(#{mode: #{kind: "force"}, u_limits: [-0.005, 0.005], lambda_r: lambda_r,
               model: model});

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
