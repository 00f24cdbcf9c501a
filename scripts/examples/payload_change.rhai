// A plant change mid-run: a 40 kg payload picked up at 4 s and released at 8 s, in the
// manner of Fig. 4-9 (GPC rejects it; compare Fig. 4-20 for MVC, `--set law="mvc"`).
//
// Link 2 starts at -60 deg and follows steps; link 1 holds 60 deg. Both are SISO adaptive
// GPC loops with the thesis' tuning (4-8b) and no prior model (4-8a). The same scenario
// also changes the line compliance of actuator 2 when `--set compliance=true` is given
// (Fig. 4-10: C2 = 2.2e-12 -> 4.4e-11 at 4 s -> 1.1e-14 at 8 s) instead of the payload.
//
// Run it:  hydrac run scripts/examples/payload_change.rhai
//          hydrac run scripts/examples/payload_change.rhai --set compliance=true

let arm = plant("arm");
arm.initial(#{theta1: 60.0, theta2: -60.0});
arm.set("payload_kg", 0.0);
sample_time(0.001);
duration(param("duration_s", 12.0));
seed(1);

let tuning = #{n1: 1, n2: 40, nu: 1, lambda_c: 1000.0, lambda_r: 0.4, model: #{lambda_f: 0.99}};
loop_siso("theta2", gpc(tuning), steps([[0.0, -60.0], [0.5, -30.0], [6.0, -45.0]]), #{input: "u2"});
loop_siso("theta1", gpc(tuning), 60.0, #{input: "u1"});

if param("compliance", false) {
    at(4.0, set_plant("c2", 4.4e-11));     // softer lines: slower hydraulics
    at(8.0, set_plant("c2", 1.1e-14));     // much stiffer lines
} else {
    let load_kg = param("load_kg", 40.0);
    at(4.0, set_plant("payload_kg", load_kg));   // pick up
    at(8.0, set_plant("payload_kg", 0.0));       // release
}

window("before", 2.0, 4.0);
window("loaded", 4.0, 8.0);
window("after", 8.0, 12.0);
