// Fig. 4-19: fig4-2.rhai's step sequence under adaptive MVC on link 2 with the thesis'
// tuning (4-14). Start, link 1 (locked, `lock1`), friction and set-points as fig4-2.rhai.

let arm = plant("arm");
arm.initial(#{theta1: 60.0, theta2: -60.0});
arm.set("payload_kg", 0.0);
arm.set("lock1", param("lock1", 1));
let coulomb_n = param("coulomb_n", 50.0);
arm.set("coulomb1", coulomb_n);
arm.set("coulomb2", coulomb_n);

sample_time(0.001);
duration(param("duration_s", 10.0));
seed(1);

// MVC tuning (4-14a) c = 0.5, lambda_r = 0.0003, lambda_f = 0.98, velocity model (4-12)
// (na = 2, nb = 1, forcing term h) started at (4-14b) a = 0, b0 = 1, h = 0. The joint
// velocity is measured (the plant's omega2; the thesis allows a measurement or a
// calculation). With the backward difference of the angle instead (`velocity_input:
// false`), the b0 estimate of the velocity model changes sign while learning (measured
// when hydrac's MVC still held its command on a b0 sign change, until the run faulted).
let c = param("c", 0.5);
let lambda_r = param("lambda_r", 0.0003);
let lambda_f = param("lambda_f", 0.98);
let law = mvc(#{mode: #{kind: "position", c: c, dt_s: 0.001, velocity_input: true},
                u_limits: [-0.005, 0.005], lambda_r: lambda_r,
                model: #{na: 2, nb: 1, lambda_f: lambda_f}});

// Learning: +-5 deg steps around -60 deg (0.5 .. 2.2 s), as fig4-2.rhai. Then steps of 20, 20, 10 and 20 deg in both
// directions, inside the joint range [-125, -35] deg and at least 20 deg from its stops.
let sp = steps([[0.0, -60.0], [0.5, -65.0], [1.0, -55.0], [1.5, -60.0],
                [2.2, -80.0], [4.0, -60.0], [6.0, -70.0], [8.0, -90.0]]);
// The loop feeds [theta2, omega2] (rad, rad/s) to the MVC; only theta2 has a set-point
// (the omega2 "set-point" 0 is not used by the law (4-13)).
loop_mimo(["theta2", "omega2"], law, [sp, 0.0],
          #{inputs: ["u2"], scale: [PI() / 180.0, PI() / 180.0]});
hold("u1", 0.0);

window("learning", 0.0, 1.9);
// Each step's window ends 0.1 s before the next step: GPC sees the set-point N2 samples
// ahead and starts moving before a step, which is not a steady-state error.
window("step 2.2 s", 2.2, 3.9);
window("step 4 s", 4.0, 5.9);
window("step 6 s", 6.0, 7.9);
window("step 8 s", 8.0, 10.0);
record(["theta1", "theta2", "omega2", "p_i2", "p_o2"]);
