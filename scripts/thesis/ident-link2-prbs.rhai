// Not a thesis figure: the identification experiment behind fig4-2.rhai's choice of a
// locked link 1. Link 2 is held near the (4-7) operating point (theta1 = 60 deg,
// theta2 = -60 deg) by a weak proportional loop (kp = 0.01 m of spool per rad, spool
// below 0.4 mm, far from its 5 mm limit) whose set-point is a +-1 deg pseudo-random binary
// sequence switching every 10 ms, so the spool command is close to an open-loop PRBS.
// Batch least squares on the log gives the arm's own third-order ARX model (4-4):
//
//   hydrac run scripts/thesis/ident-link2-prbs.rhai --out /tmp/prbs
//   hydrac identify /tmp/prbs/run.mcap --u '/actuator.u[1]' --y '/loop/theta2.measured' \
//       --na 3 --nb 2
//
// (the log is in degrees: multiply the b's by pi/180 to compare with (4-7)). Measured with
// the defaults (coulomb 50 N): lock1 = 1 gives a1..a3 within 1 % and b0..b2 within 9 % of
// (4-7); lock1 = 0 (link 1 free, its cylinder locked by the closed-centre valve) gives
// b0 +98 %, b1 +82 %.

let arm = plant("arm");
arm.initial(#{theta1: 60.0, theta2: -60.0});
arm.set("payload_kg", 0.0);
arm.set("lock1", param("lock1", 1));
let coulomb_n = param("coulomb_n", 50.0);
arm.set("coulomb1", coulomb_n);
arm.set("coulomb2", coulomb_n);
sample_time(0.001);
duration(param("duration_s", 4.0));
seed(1);

let amp = param("amp_deg", 1.0);
let hold_ms = param("hold_ms", 10);
let kp = param("kp", 0.01);
// A linear congruential generator: the same sequence on every run.
let pts = [[0.0, -60.0]];
let s = 12345;
let k = 1;
let n = 4000 / hold_ms;
while k < n {
    s = (s * 1103515245 + 12345) % 2147483648;
    let v = if (s / 65536) % 2 == 0 { -60.0 + amp } else { -60.0 - amp };
    pts.push([k * hold_ms * 0.001, v]);
    k += 1;
}
let law = pid(#{kp: kp, ki: 0.0, kd: 0.0, u_limits: [-0.005, 0.005]});
loop_siso("theta2", law, steps(pts), #{input: "u2", scale: PI() / 180.0});
hold("u1", 0.0);
record(["theta1", "theta2", "omega2", "p_i2", "p_o2"]);
