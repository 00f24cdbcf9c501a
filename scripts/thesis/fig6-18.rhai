// Figs. 6-18 .. 6-20 (and, through --set load_kg=81.65, Fig. 6-21): adaptive minimum
// variance control steps the piston of the chapter-6 test station through the valve's
// dead-band, with fig6-6.rhai's set-points.
//
// Thesis settings used as given: the `rig` station (dead-band +-0.4 V, linear range
// +-1.8 V, 7 MPa), T = 10 ms, the velocity model (6-11) (na = 2, nb = 1, forcing term h)
// on the backward difference of two consecutive positions, law (4-13) with tuning (6-15)
// c1 = 0.5, lambda_r = 0.02, lambda_f = 0.99, started from an off-line estimate, the sum
// of D kept in [10, 18] and the sum of U in [9, 100].
//
// Choices where the text is silent (ours, documented):
// - The starting model: the off-line experiment of section 6.1.3 on our station
//   (`ident-rig.rhai`, `hydrac identify --na 2 --nb 1 --y-derivative`):
//   a = (-1.5068, 0.6234), b = (6.739e-3, 1.0890e-2), h = -9.6e-5 (nrmse 6 %), against
//   (6-14)'s a = (-1.167, 0.264), b = (5.19e-3, 7.03e-3), h = 2.37e-3: the b's are 30 to
//   55 % larger; the poles differ (ours a complex pair of radius 0.79, (6-14)'s real 0.86
//   and 0.31). `--set start=thesis` starts from (6-14).
// - P0 = (18 / 5) I: the D sum starts at its upper bound.
// - Estimation gate: the text describes it for GPC only; we use it for MVC too (the same
//   dead-band, the same drift it prevents); `--set gate_band_v=0` turns it off.
// - The controller knows the +-1.8 V range (`u_limits`).
// - Set-points, windows, units (metres, volts; the model's output in m/s) and noise as
//   fig6-6.rhai.

let load_kg = param("load_kg", 0.0);
let rig = plant("rig");
rig.set("load_kg", load_kg);
rig.set("noise_x", param("noise_x_m", 0.0));
rig.set("dead_band_v", param("dead_band_v", 0.4));
rig.initial(#{x: 0.15});
sample_time(0.01);
duration(param("duration_s", 15.0));
seed(1);

let c1 = param("c1", 0.5);
let lambda_r = param("lambda_r", 0.02);
let lambda_f = param("lambda_f", 0.99);
let gate_band_v = param("gate_band_v", 0.4);
let start = param("start", "offline");
let theta0 = if start == "thesis" {
    [-1.167, 0.264, 0.00519, 0.00703, 0.00237]                    // (6-14)
} else if start == "offline" {
    [-1.5068, 0.6234, 6.739e-3, 1.0890e-2, -9.6e-5]
} else {
    throw `start must be "offline" or "thesis", got "${start}"`;
};
let model = #{na: 2, nb: 1, lambda_f: lambda_f, p0_diag: param("p0", 18.0 / 5.0),
              theta0: theta0, adapt: param("adapt", true)};
if param("bounds", true) { model.d_sum_bounds = [10.0, 18.0]; model.u_sum_bounds = [9.0, 100.0]; }
let cfg = #{mode: #{kind: "position", c: c1, dt_s: 0.01, velocity_input: false},
            lambda_r: lambda_r, u_limits: [-1.8, 1.8], model: model};
if gate_band_v > 0.0 { cfg.gate_band = gate_band_v; }
let law = mvc(cfg);

let sp = steps([[0.0, 0.15], [0.5, 0.20], [3.0, 0.10], [6.0, 0.18], [9.0, 0.13],
                [12.0, 0.135]]);
loop_siso("x", law, sp, #{input: "u"});

window("learning", 0.0, 2.9);
window("step 3 s", 3.0, 5.7);
window("step 6 s", 6.0, 8.7);
window("step 9 s", 9.0, 11.7);
window("step 12 s", 12.0, 15.0);
record(["x", "v", "p_s", "p_i", "p_o"]);
