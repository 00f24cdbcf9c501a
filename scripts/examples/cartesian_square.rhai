// The 0.5 m Cartesian square of Fig. 4-16 / Fig. 4-25, tracked by one MIMO adaptive GPC
// on the tip position (x, y), with a 40 kg load picked up at the far corner at 12 s.
// Also the speed benchmark of issue 5: 25 s at 1 kHz with every topic logged at every
// sample (`hydrac run scripts/examples/cartesian_square.rhai --profile`).
//
// The tip starts at theta1 = 60 deg, theta2 = -60 deg (x = 1.5 m, y = 0.866 m for the
// 1 m links of Table 4-1). The square's upper-left corner is placed at the start, so the
// first three seconds hold the position; the tip then goes right, down, left and up at
// 5 s per side. The thesis describes its path only in prose (start beside the corner,
// lower-right corner reached at 12 s); the uniform 5 s sides are our choice.

let arm = plant("arm");
arm.initial(#{theta1: 60.0, theta2: -60.0});
sample_time(0.001);
duration(param("duration_s", 25.0));
seed(1);

let x0 = 1.5;
let y0 = 0.8660254;
let side = param("side_m", 0.5);
// Waypoints (t, x, y): hold, then clockwise around the square.
let sq = path([
    [0.0, x0, y0], [3.0, x0, y0],
    [8.0, x0 + side, y0],
    [13.0, x0 + side, y0 - side],
    [18.0, x0, y0 - side],
    [23.0, x0, y0],
]);
loop_mimo(["x", "y"], mimo_gpc(#{nu: 1}), sq, #{inputs: ["u1", "u2"]});
at(12.0, set_plant("payload_kg", 40.0));

window("tracking", 3.0, 23.0);
