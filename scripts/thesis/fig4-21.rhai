// Fig. 4-21: fig4-10.rhai's compliance changes (C2 2.2e-12 -> 4.4e-11 at 4 s -> 1.1e-14
// at 8 s) under adaptive MVC on link 2 with the thesis' tuning (4-14). Everything else as
// fig4-10.rhai (set-points, windows, and the same estimation gate as GPC's).

let arm = plant("arm");
arm.initial(#{theta1: 60.0, theta2: -60.0});
arm.set("payload_kg", 0.0);
// Link 1: no control effort, its closed-centre valve locks the cylinder hydraulically
// (lock1 = 0, the thesis' "no control effort on link 1"). With the joint held rigidly
// instead (`--set lock1=1`) GPC's step with the change is worse still (IAE x55 and 89 %
// overshoot with 40 kg, x5.7 and 37 % with the soft line, measured on the 5 deg steps).
arm.set("lock1", param("lock1", 0));
let coulomb_n = param("coulomb_n", 50.0);
arm.set("coulomb1", coulomb_n);
arm.set("coulomb2", coulomb_n);
sample_time(0.001);
duration(param("duration_s", 12.0));
seed(1);

// MVC tuning (4-14a) c = 0.5, lambda_r = 0.0003, lambda_f = 0.98, velocity model (4-12)
// (na = 2, nb = 1, forcing term h) started at (4-14b) a = 0, b0 = 1, h = 0. The joint
// velocity is measured (the plant's omega2; the thesis allows a measurement or a
// calculation). With the backward difference of the angle instead (`velocity_input:
// false`), the b0 estimate of the velocity model changes sign while learning (measured
// when hydrac's MVC still held its command on a b0 sign change, until the run faulted).
// Fair tuning (checked on the first version of these scripts: 15 deg steps, no gate, and
// MVC still holding on a b0 sign change; one setting changed at a time around (4-14),
// payload and compliance runs): lambda_f 0.98 / 0.99 / 0.995, lambda_r 1e-4 / 3e-4 / 1e-3, c 0.3 / 0.5
// / 0.7. For the payload change (4-14) gives the lowest IAE summed over the two windows at
// rest after the changes (1.13 deg s; the others 1.21 .. 36, and lambda_r = 1e-4 faults);
// with the soft line every setting either faults (b0 changes sign) or overshoots the step
// with the soft line by 90 .. 110 %.
let c = param("c", 0.5);
let lambda_r = param("lambda_r", 0.0003);
let lambda_f = param("lambda_f", 0.98);
// The estimation gate of fig4-9.rhai, the same for both laws (0 = none).
let gate_band = param("gate_band", 0.00002);
let gate = if gate_band > 0.0 { gate_band } else { () };
let law = mvc(#{gate_band: gate, mode: #{kind: "position", c: c, dt_s: 0.001, velocity_input: true},
                u_limits: [-0.005, 0.005], lambda_r: lambda_r,
                model: #{na: 2, nb: 1, lambda_f: lambda_f}});

// Learning steps until 2 s, then the same step before, with and after the change (see the
// header); step_deg = 15 gives the saturating steps of the first version of this script.
let lo = -60.0 - param("step_deg", 5.0);
let sp = steps([[0.0, -60.0], [0.5, lo], [1.0, -60.0], [1.5, lo], [2.0, -60.0], [3.0, lo],
                [6.0, -60.0], [7.0, lo], [10.0, -60.0], [11.0, lo]]);
// The loop feeds [theta2, omega2] (rad, rad/s) to the MVC; only theta2 has a set-point
// (the omega2 "set-point" 0 is not used by the law (4-13)).
loop_mimo(["theta2", "omega2"], law, [sp, 0.0],
          #{inputs: ["u2"], scale: [PI() / 180.0, PI() / 180.0]});
hold("u1", 0.0);

at(4.0, set_plant("c2", param("c2_soft", 4.4e-11)));
at(8.0, set_plant("c2", param("c2_stiff", 1.1e-14)));

// GPC anticipates a set-point change N2 samples ahead, so the step windows start 0.1 s
// before their step (the arm's motion before the step is part of the step's error) and
// every window ends 0.1 s before the next change. "period 4 s" and "period 8 s" hold each
// change at rest and the two steps that follow it: the effect of a change shows mostly
// when the arm moves, so the GPC/MVC comparison is over these.
window("step unloaded", 1.9, 2.9);
window("change 4 s", 4.0, 5.9);
window("step soft", 5.9, 6.9);
window("change 8 s", 8.0, 9.9);
window("step stiff", 9.9, 10.9);
window("period 4 s", 4.0, 7.9);
window("period 8 s", 8.0, 11.9);
record(["theta1", "theta2", "omega2", "p_i2", "p_o2"]);
