// Figs. 5-28 / 5-29: Cartesian force control in x and y with one MIMO adaptive GPC on
// (fx, fy), step and ramp set-points, and both environments doubling their stiffness
// (k_e 5000 -> 10000 N/m) at 15 s.
//
// Thesis settings used as given: those of fig5-25.rhai (arm, environments, models (5-11)
// from the same start, tuning N1 = 1, N2 = 17, Nu = 1, lambda_c = 1, lambda_r = 0.35,
// lambda_f = 0.99, (3-22) regularization), and the stiffness change at 15 s.
//
// Choices where the text is silent (ours): start, attached environments, estimator
// start and (3-22) caps (c_i = 1 for the a's, P0 for the b's and h) as fig5-25.rhai; with
// equal caps c_i = P0 (--set dcap_a=1e7) the fy step at 12 s overshoots 318 % and moves fx
// by 247 N (measured), with these caps 6.3 % and 2.1 N; the set-points (described only as steps and ramps): fx 100 N at
// 0.5 s, a ramp to 250 N over [4, 8] s, held; fy 100 N at 0.5 s, a ramp to 200 N over
// [5, 9] s, held, then a step to 150 N at 12 s; the change applies to both axes at once.

let arm = plant("arm");
arm.initial(#{theta1: 70.0, theta2: -100.0});
let coulomb_n = param("coulomb_n", 50.0);
arm.set("coulomb1", coulomb_n);
arm.set("coulomb2", coulomb_n);
let contact = param("contact", 2.0);
let k_ex = param("k_ex", 5000.0);
arm.set("contact_x", contact);
arm.set("wall_x", 1.20805);
arm.set("kx", k_ex);
arm.set("dx", param("d_ex", 80.0));
arm.set("mx", 0.0);
arm.set("contact_y", contact);
arm.set("wall_y", 0.43969);
arm.set("ky", k_ex);
arm.set("dy", param("d_ex", 80.0));
arm.set("my", 0.0);
sample_time(0.001);
duration(param("duration_s", 20.0));
seed(1);

let nu = param("nu", 1);
let n1 = param("n1", 1);
let n2 = param("n2", 17);
let lambda_c = param("lambda_c", 1.0);
let lambda_r = param("lambda_r", 0.35);
let lambda_f = param("lambda_f", 0.99);
let t_filter = param("t_filter", 0.0);      // beyond the thesis; 0 = none
let p0 = param("p0", 1.0e7);
let dcap = param("dcap", p0);               // (3-22) caps c_i of the b's and h; 0 = off
let dcap_a = param("dcap_a", 1.0);          // (3-22) caps c_i of the six a's
let model = #{na: 6, nb: 5, lambda_f: lambda_f, p0_diag: p0};
if dcap > 0.0 {
    let caps = [];
    for i in 0..6 { caps.push(dcap_a); }
    for i in 6..19 { caps.push(dcap); }
    model.d_cap = caps;
}
let ch_x = #{n1: n1, n2: n2, lambda_c: lambda_c, lambda_r: lambda_r, model: model};
let ch_y = #{n1: n1, n2: n2, lambda_c: lambda_c, lambda_r: lambda_r, model: model};
if t_filter != 0.0 { ch_x.t_filter = [t_filter]; ch_y.t_filter = [t_filter]; }

let sp_x = steps([[0.0, 0.0], [0.5, 100.0]]) + ramp(4.0, 0.0, 8.0, 150.0);
let sp_y = steps([[0.0, 0.0], [0.5, 100.0], [12.0, 50.0]]) + ramp(5.0, 0.0, 9.0, 100.0);
loop_mimo(["fx", "fy"], mimo_gpc(#{nu: nu, u_limits: [-0.005, 0.005], channels: [ch_x, ch_y]}),
          [sp_x, sp_y], #{inputs: ["u1", "u2"]});

at(15.0, set_plant("kx", 2.0 * k_ex));
at(15.0, set_plant("ky", 2.0 * k_ex));

window("learning", 0.0, 3.9);
window("x ramp", 5.0, 8.0);
window("y ramp", 6.0, 9.0);
window("y step 12 s", 12.0, 14.9);
window("stiffer", 15.0, 20.0);
window("recovered", 16.0, 20.0);
record(["theta1", "theta2", "x", "y", "fx", "fy", "p_i1", "p_o1", "p_i2", "p_o2"]);
