// Figs. 6-40 .. 6-43 (and, through --set k_env=6940, Figs. 6-44 and 6-45): adaptive
// minimum variance control of the contact force on the test station's springs, with
// fig6-27.rhai's set-up and set-points.
//
// Thesis settings used as given: the `rig_spring` station (dead-band +-0.4 V, linear
// range +-1.8 V, 7 MPa), 3404 N/m (6940 N/m with --set k_env=6940), T = 10 ms, the force
// model (6-22) for MVC too (law (5-8)), tuning lambda_r = 0.03, lambda_f = 0.99 (printed
// as (6-26); the 6940 N/m paragraph calls it (6-27)), the starting model and the D and U
// bounds of the GPC force runs (sum of D in [0.04, 1], sum of U in [-1, 2]).
//
// Choices where the text is silent (ours, documented): as fig6-27.rhai (our off-line
// start, `--set start=thesis` for (6-24); P0 = (1 / 7) I; the estimation gate in the
// dead-band, `--set gate_band_v=0` turns it off; one-sided springs pre-loaded to 40 N;
// set-points 40, 60, 30, 40 (the 10 N step) and 80 N; newtons and volts; no noise).
// - `--set ten_n_tail=1` (for the report's check of "a 10 N step can fail to move the
//   piston"): three more 10 N steps, 70, 80 and 70 N at 17, 20 and 23 s (the run then
//   lasts 26 s), so 10 N steps also follow offsets of both signs. Off by default.
// - `--set probe_at_s=T --set probe_step_n=D` (for the report's test of the same claim
//   in both directions): the set-points of the run with the 10 N tail up to T, then a
//   change of D N at T, and the run ends at T + 3 s. The report runs +10 and -10 N from
//   each settled state (T = 5, 8, 11, 14, 17, 20, 23) and checks each outcome against
//   the band it computes from the log. Off (0) by default; not together with ten_n_tail.
let k_env = param("k_env", 3404.0);
let rig = plant("rig_spring");
rig.set("k_env", k_env);
rig.set("noise_f", param("noise_f_n", 0.0));
rig.set("dead_band_v", param("dead_band_v", 0.4));
rig.initial(#{x: 0.15 + 40.0 / k_env});
sample_time(0.01);
let ten_n_tail = param("ten_n_tail", 0) != 0;
let probe_at_s = param("probe_at_s", 0.0);
let probe_step_n = param("probe_step_n", 0.0);
let probing = probe_at_s != 0.0;
if probing && ten_n_tail {
    throw "probe_at_s and ten_n_tail both set the steps after 17 s: set one of them";
}
if probing && (probe_at_s < 1.0 || probe_at_s > 23.0 || probe_step_n == 0.0) {
    throw `probe_at_s must lie in [1, 23] s and probe_step_n must not be 0, got ${probe_at_s} s and ${probe_step_n} N`;
}
duration(param("duration_s", if ten_n_tail { 26.0 } else if probing { probe_at_s + 3.0 } else { 17.0 }));
seed(1);

let lambda_r = param("lambda_r", 0.03);
let lambda_f = param("lambda_f", 0.99);
let gate_band_v = param("gate_band_v", 0.4);
let start = param("start", "offline");
let theta0 = if start == "thesis" {
    [-1.350, -0.0207, 0.369, 0.380, -0.635, 1.874, -0.0517]       // (6-24)
} else if start == "offline" {
    [-2.3129, 1.8282, -0.5298, 0.36553, 0.69863, 0.24734, -0.55096]
} else {
    throw `start must be "offline" or "thesis", got "${start}"`;
};
let model = #{na: 3, nb: 2, lambda_f: lambda_f, p0_diag: param("p0", 1.0 / 7.0),
              theta0: theta0, adapt: param("adapt", true)};
if param("bounds", true) { model.d_sum_bounds = [0.04, 1.0]; model.u_sum_bounds = [-1.0, 2.0]; }
let cfg = #{mode: #{kind: "force"}, lambda_r: lambda_r, u_limits: [-1.8, 1.8], model: model};
if gate_band_v > 0.0 { cfg.gate_band = gate_band_v; }
let law = mvc(cfg);

let points = [[0.0, 40.0], [5.0, 60.0], [8.0, 30.0], [11.0, 40.0], [14.0, 80.0]];
if ten_n_tail || probing { points += [[17.0, 70.0], [20.0, 80.0], [23.0, 70.0]]; }
if probing {
    let kept = [];
    for p in points { if p[0] < probe_at_s { kept.push(p); } }
    kept.push([probe_at_s, kept[kept.len() - 1][1] + probe_step_n]);
    points = kept;
}
loop_siso("f", law, steps(points), #{input: "u"});

window("preload", 0.0, 4.6);
window("step 5 s", 5.0, 7.6);
window("step 8 s", 8.0, 10.6);
window("step 11 s", 11.0, 13.6);
window("step 14 s", 14.0, 17.0);
if probing { window("probe", probe_at_s, probe_at_s + 3.0); }
if ten_n_tail {
    window("step 17 s", 17.0, 20.0);
    window("step 20 s", 20.0, 23.0);
    window("step 23 s", 23.0, 26.0);
}
record(["x", "v", "f", "p_s", "p_i", "p_o"]);
