// Fig. 4-10: the line compliance of actuator 2 changes from 2.2e-12 to 4.4e-11 m^5/N at
// t = 4 s (20x softer: hydraulic natural frequency 92 -> 21 rad/s) and to 1.1e-14 m^5/N at
// t = 8 s (200x stiffer than nominal: 1305 rad/s), under SISO adaptive GPC (4-8).
// Fig. 4-21 (fig4-21.rhai) is the same scenario under MVC.
//
// Set-points, start and link 1 as fig4-9.rhai (identical 15 deg steps before, during and
// after the soft period; constant set-point over the change windows [4, 5.9) and [8, 9.9)).

let arm = plant("arm");
arm.initial(#{theta1: 60.0, theta2: -60.0});
arm.set("payload_kg", 0.0);
// Link 1: no control effort, its closed-centre valve locks the cylinder hydraulically
// (lock1 = 0, the thesis' "no control effort on link 1"). With the joint held rigidly
// instead (`--set lock1=1`) GPC's step with the change overshoots more (16 % with 40 kg,
// 20 % with the soft line, measured) and MVC faults (its b0 estimate changes sign).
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

let sp = steps([[0.0, -60.0], [0.5, -75.0], [2.0, -60.0], [3.0, -75.0],
                [6.0, -60.0], [7.0, -75.0], [10.0, -60.0], [11.0, -75.0]]);
loop_siso("theta2", law, sp, #{input: "u2", scale: PI() / 180.0});
hold("u1", 0.0);

at(4.0, set_plant("c2", param("c2_soft", 4.4e-11)));
at(8.0, set_plant("c2", param("c2_stiff", 1.1e-14)));

// Windows end 0.1 s before the next set-point change (GPC anticipates changes N2
// samples ahead). "period 4 s" and "period 8 s" hold each change at rest and the two
// steps that follow it: a compliance change at rest disturbs nothing (the arm is still),
// its effect shows only when the arm moves, so the GPC/MVC comparison is over these.
window("step unloaded", 2.0, 2.9);
window("change 4 s", 4.0, 5.9);
window("step soft", 6.0, 6.9);
window("change 8 s", 8.0, 9.9);
window("step stiff", 10.0, 10.9);
window("period 4 s", 4.0, 7.9);
window("period 8 s", 8.0, 11.9);
record(["theta1", "theta2", "omega2", "p_i2", "p_o2"]);
