// Fig. 4-25 (and 4-26): the Cartesian square tracked by one MIMO adaptive GPC on the tip
// position (x, y), picking up 40 kg at the lower-right corner at t = 12 s. Fig. 4-16
// (fig4-16.rhai) is the same path with two SISO joint GPCs.
//
// Thesis settings used as given: Table 4-1 arm, T = 1 ms, 0.5 m square, the tip starting
// 0.256 m above and 0.342 m left of the square's upper-left corner, a step to that corner
// held for the first seconds, the path from 3 s, the lower-right corner at 12 s where
// 40 kg is picked up, 10 s back to the upper-left corner via the lower-left one; models
// (4-16) (na = 5, nb = 4 per input, h) from a = 0, b_i0 = 1; both channels N1 = 1,
// N2 = 27, Nu = 1, lambda_c = 1, lambda_r = 0.15, lambda_f = 0.99.
//
// Choices where the text is silent (ours):
// - Where the square is: upper-left corner (1.0, 1.0) m, so all four corners are inside
//   the joint ranges (the start is then (0.658, 1.256) m: theta1 = 107.20, theta2 = -89.70
//   deg). The thesis' own numbers, with its 60/-60 deg start, put the square out of reach.
// - The first half of the path goes right then down (4.5 s per side, 3 s .. 12 s), the
//   second half left then up (5 s per side, 12 s .. 22 s); 25 s in all.
// - The loop sees metres (the thesis' Cartesian unit).

let arm = plant("arm");
arm.initial(#{theta1: 107.2002, theta2: -89.6992});
let coulomb_n = param("coulomb_n", 50.0);
arm.set("coulomb1", coulomb_n);
arm.set("coulomb2", coulomb_n);
sample_time(0.001);
duration(param("duration_s", 25.0));
seed(1);

let n1 = param("n1", 1);
let n2 = param("n2", 27);
let nu = param("nu", 1);
let lambda_c = param("lambda_c", 1.0);
let lambda_r = param("lambda_r", 0.15);
let lambda_f = param("lambda_f", 0.99);
let ch = #{n1: n1, n2: n2, lambda_c: lambda_c, lambda_r: lambda_r,
           model: #{na: 5, nb: 4, lambda_f: lambda_f}};

let sq = path([[0.0, 0.658, 1.256], [0.001, 1.0, 1.0], [3.0, 1.0, 1.0], [7.5, 1.5, 1.0],
               [12.0, 1.5, 0.5], [17.0, 1.0, 0.5], [22.0, 1.0, 1.0]]);
loop_mimo(["x", "y"], mimo_gpc(#{nu: nu, u_limits: [-0.005, 0.005], channels: [ch, ch]}), sq,
          #{inputs: ["u1", "u2"]});
at(12.0, set_plant("payload_kg", param("load_kg", 40.0)));

window("tracking", 3.0, 22.0);
record(["theta1", "theta2", "x", "y", "p_i1", "p_o1", "p_i2", "p_o2"]);
