// Figs. 4-16 / 4-17: fig4-25.rhai's Cartesian square (same start, path, timing and 40 kg
// at 12 s) tracked by two independent SISO adaptive GPCs on the joints, whose set-points
// are the path's inverse kinematics (elbow down: theta2 < 0).
//
// Thesis settings used as given: link 2 tuned as (4-8), link 1 as (4-9b) N1 = 1, N2 = 60,
// Nu = 1, lambda_c = 3000, lambda_r = 0.4, lambda_f = 0.99, both from (4-8a)/(4-9a).
// The joint loops see radians; the laws run as one-channel mimo_gpc (see fig4-2.rhai).
//
// Choices where the text is silent (ours):
// - The start (default, `learn = 0`): fig4-25.rhai's, tip (0.658, 1.256) stepping to the
//   square's corner (1, 1) at t = 0. For the joints that is a 17.2 deg step of link 1 at
//   once, under the (4-8a)/(4-9a) start (no model).
// - `--set learn=1` (beyond the thesis' figure; the report shows it as a second SISO
//   row): start at the corner (theta1 90, theta2 -90 deg) and give both joints +-5 deg
//   learning steps during [0.5, 2.2] s, staggered by 0.2 s, before the square starts at
//   3 s, as fig4-14.rhai does.
let learn = param("learn", 0) != 0;

let arm = plant("arm");
if learn {
    arm.initial(#{theta1: 90.0, theta2: -90.0});
} else {
    arm.initial(#{theta1: 107.2002, theta2: -89.6992});
}
let coulomb_n = param("coulomb_n", 50.0);
arm.set("coulomb1", coulomb_n);
arm.set("coulomb2", coulomb_n);
sample_time(0.001);
duration(param("duration_s", 25.0));
seed(1);

let n2_theta1 = param("n2_theta1", 60);
let n2_theta2 = param("n2_theta2", 40);
let lambda_c_theta1 = param("lambda_c_theta1", 3000.0);
let lambda_c_theta2 = param("lambda_c_theta2", 1000.0);
let lambda_r = param("lambda_r", 0.4);
let lambda_f = param("lambda_f", 0.99);
let nu = param("nu", 1);
let n1 = param("n1", 1);
let law = |n2, lc| mimo_gpc(#{nu: nu, u_limits: [-0.005, 0.005], channels: [#{n1: n1,
    n2: n2, lambda_c: lc, lambda_r: lambda_r, model: #{na: 3, nb: 2, lambda_f: lambda_f}}]});

// The path (t, x, y) of fig4-25.rhai, piecewise linear, and its inverse kinematics for
// links of 1 m.
fn tip(t, learn) {
    let p = [[0.0, 1.0, 1.0], [3.0, 1.0, 1.0], [7.5, 1.5, 1.0], [12.0, 1.5, 0.5],
             [17.0, 1.0, 0.5], [22.0, 1.0, 1.0]];
    if t < 0.001 && !learn { return [0.658, 1.256]; }
    if t >= 22.0 { return [1.0, 1.0]; }
    for i in 0..5 {
        let a = p[i]; let b = p[i + 1];
        if t < b[0] {
            let s = (t - a[0]) / (b[0] - a[0]);
            return [a[1] + s * (b[1] - a[1]), a[2] + s * (b[2] - a[2])];
        }
    }
    [1.0, 1.0]
}
fn ik(t, which, learn) {
    let q = tip(t, learn);
    let x = q[0]; let y = q[1];
    let c2 = (x * x + y * y - 2.0) / 2.0;
    let t2 = -acos(c2);
    let t1 = atan(y, x) - atan(sin(t2), 1.0 + cos(t2));
    if which == 1 { t1 * 180.0 / PI() } else { t2 * 180.0 / PI() }
}
let sp1 = traj_fn(|t| ik(t, 1, learn));
let sp2 = traj_fn(|t| ik(t, 2, learn));
if learn {
    sp1 = sp1 + steps([[0.0, 0.0], [0.5, 5.0], [1.0, 0.0], [1.5, -5.0], [2.0, 0.0]]);
    sp2 = sp2 + steps([[0.0, 0.0], [0.7, 5.0], [1.2, 0.0], [1.7, -5.0], [2.2, 0.0]]);
}
loop_siso("theta1", law.call(n2_theta1, lambda_c_theta1), sp1,
          #{input: "u1", scale: PI() / 180.0});
loop_siso("theta2", law.call(n2_theta2, lambda_c_theta2), sp2,
          #{input: "u2", scale: PI() / 180.0});
at(12.0, set_plant("payload_kg", param("load_kg", 40.0)));

window("tracking", 3.0, 22.0);
record(["theta1", "theta2", "x", "y", "p_i1", "p_o1", "p_i2", "p_o2"]);
