// Fig. 4-23: fig4-13.rhai's cosine set-point under adaptive MVC on link 2 with the
// thesis' tuning (4-14).

let arm = plant("arm");
arm.initial(#{theta1: 60.0, theta2: -60.0});
arm.set("payload_kg", 0.0);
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
// false`), the b0 estimate of the velocity model changes sign while learning (an earlier
// hydrac MVC then held its command until the run faulted; it no longer holds, see mvc.rs).
let c = param("c", 0.5);
let lambda_r = param("lambda_r", 0.0003);
let lambda_f = param("lambda_f", 0.98);
let law = mvc(#{mode: #{kind: "position", c: c, dt_s: 0.001, velocity_input: true},
                u_limits: [-0.005, 0.005], lambda_r: lambda_r,
                model: #{na: 2, nb: 1, lambda_f: lambda_f}});

// Fig. 4-11's cosine is given only as a picture; ours: a 10 deg step at 0.5 s for the
// model to learn on, then from 3 s a 20 deg peak-to-peak cosine of period 4 s around
// -60 deg (from -50 down to -70 and back), for two periods.
let sp = traj_fn(|t| if t < 0.5 { -60.0 } else if t < 3.0 { -50.0 }
                     else if t < 11.0 { -60.0 + 10.0 * cos(2.0 * PI() * (t - 3.0) / 4.0) }
                     else { -50.0 });
// The loop feeds [theta2, omega2] (rad, rad/s) to the MVC; only theta2 has a set-point
// (the omega2 "set-point" 0 is not used by the law (4-13)).
loop_mimo(["theta2", "omega2"], law, [sp, 0.0],
          #{inputs: ["u2"], scale: [PI() / 180.0, PI() / 180.0]});
hold("u1", 0.0);

window("learning", 0.0, 2.9);
window("cosine", 5.0, 11.0);
record(["theta1", "theta2", "omega2", "p_i2", "p_o2"]);
