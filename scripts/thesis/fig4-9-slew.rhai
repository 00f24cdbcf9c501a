// The valve's speed limit for fig4-9.rhai: the same arm, payload change and set-points,
// but link 2 under a saturating proportional loop (kp = 5 m of spool per rad: the spool sits
// at its +-5 mm limit through most of each step). Not a thesis figure: it measures the
// fastest the arm can move on these steps with and without the 40 kg, so that the report
// can tell how much of GPC's slower loaded step is the valve's flow limit (`--set
// step_deg=15` for the 15 deg steps of the first version of fig4-9.rhai).

let arm = plant("arm");
arm.initial(#{theta1: 60.0, theta2: -60.0});
arm.set("payload_kg", 0.0);
// Link 1 as fig4-9.rhai.
arm.set("lock1", param("lock1", 0));
let coulomb_n = param("coulomb_n", 50.0);
arm.set("coulomb1", coulomb_n);
arm.set("coulomb2", coulomb_n);
sample_time(0.001);
duration(param("duration_s", 12.0));
seed(1);

let law = pid(#{kp: param("kp", 5.0), ki: 0.0, kd: 0.0, u_limits: [-0.005, 0.005]});

// The set-points of fig4-9.rhai.
// Learning steps until 2 s, then the same step before, with and after the change (see the
// header); step_deg = 15 gives the saturating steps of the first version of this script.
let lo = -60.0 - param("step_deg", 5.0);
let sp = steps([[0.0, -60.0], [0.5, lo], [1.0, -60.0], [1.5, lo], [2.0, -60.0], [3.0, lo],
                [6.0, -60.0], [7.0, lo], [10.0, -60.0], [11.0, lo]]);
loop_siso("theta2", law, sp, #{input: "u2", scale: PI() / 180.0});
hold("u1", 0.0);

let load_kg = param("load_kg", 40.0);
at(4.0, set_plant("payload_kg", load_kg));
at(8.0, set_plant("payload_kg", 0.0));

window("step unloaded", 1.9, 2.9);
window("step loaded", 5.9, 6.9);
record(["theta1", "theta2", "omega2", "p_i2", "p_o2"]);
