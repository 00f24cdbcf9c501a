// Figs. 6-6 .. 6-8 (and, through --set, Figs. 6-9 .. 6-13 and the 180 lb load of
// Fig. 6-14): adaptive SISO GPC steps the piston of the chapter-6 single-cylinder test
// station, through the valve's dead-band.
//
// Thesis settings used as given: the `rig` station (valve dead-band +-0.4 V, linear range
// +-1.8 V, supply 7 MPa), T = 10 ms, the position model (6-9) (na = 3, nb = 2, forcing
// term h), tuning (6-13) N1 = 1, N2 = 22, Nu = 1, lambda_c = 0.005, lambda_r = 1.0,
// lambda_f = 0.99, started from an off-line estimate, estimation switched off while the
// command is inside the dead-band, the sum of D kept in [10, 100] and the sum of U in
// [0, 1.2].
//
// Choices where the text is silent (ours, documented):
// - The starting model. The thesis' (6-12) is an off-line estimate from its hardware; ours
//   is the same experiment on our simulated station (`ident-rig.rhai`, batch least
//   squares with `hydrac identify`, position model): a = (-2.3251, 1.7916, -0.4613),
//   b = (5.564e-5, 1.4752e-4, 1.539e-5), h = 7.96e-4 (nrmse 0.65 %). Its a's are within
//   4 % of (6-12)'s a = (-2.3, 1.82, -0.48) coefficient by coefficient; its b's sum to
//   41 % of (6-12)'s (1.1e-4, 2.5e-4, 1.8e-4): the dead-band takes 0.4 V off every
//   command, which the linear fit books as a smaller gain (the linearized station without its dead-band,
//   `hydrac linearize --plant rig --input u --output x --dt 0.01`, has b = (1.16e-4,
//   3.80e-4, 0.78e-4), close to (6-12)). `--set start=thesis` starts from (6-12) itself;
//   `--set start=linear` (beyond the thesis) from that linearization.
// - Initial covariance P0 = (100 / 7) I: the D sum starts at its upper bound (the thesis
//   gives no P0; the bound would clip any larger one at the first update).
// - The controller knows the +-1.8 V range (`u_limits`), as the chapter-4/5 scripts know
//   the spool limit; the gate band is the dead-band, 0.4 V (`--set gate_band_v=0` turns
//   the gate off).
// - Set-points: 0.15 m (mid-stroke, the start) until 0.5 s, then 0.20 m (the learning
//   step: the thesis' "overshoot at the very beginning"), then steps from 3 s on of
//   -100, +80, -50 and +5 mm, the last one smaller than the piston moves in one sample at
//   full command, within the 0.3 m stroke and at least 0.1 m from its ends. The claims
//   are checked on the steps from 3 s. The figure's time axis and step sizes are not in
//   the text.
// - The loop sees metres and volts, the units of (6-12) (b ~ 1e-4 m per V).
// - Sensor noise: none (`--set noise_x_m=...` adds seeded Gaussian noise, m).

let load_kg = param("load_kg", 0.0);
let rig = plant("rig");
rig.set("load_kg", load_kg);
rig.set("noise_x", param("noise_x_m", 0.0));
rig.set("dead_band_v", param("dead_band_v", 0.4));
rig.initial(#{x: 0.15});
sample_time(0.01);
duration(param("duration_s", 15.0));
seed(1);

let n1 = param("n1", 1);
let n2 = param("n2", 22);
let nu = param("nu", 1);
let lambda_c = param("lambda_c", 0.005);
let lambda_r = param("lambda_r", 1.0);
let lambda_f = param("lambda_f", 0.99);
let gate_band_v = param("gate_band_v", 0.4);
let start = param("start", "offline");
let theta0 = if start == "thesis" {
    [-2.3, 1.82, -0.48, 0.00011, 0.00025, 0.00018, 0.0]          // (6-12)
} else if start == "linear" {
    // hydrac's own (beyond the thesis): `hydrac linearize --plant rig --input u --output x
    // --dt 0.01`, the station's ZOH model without its dead-band.
    [-2.27630, 1.72563, -0.44933, 1.16105e-4, 3.79806e-4, 7.7777e-5, 0.0]
} else if start == "offline" {
    [-2.3251, 1.7916, -0.4613, 5.564e-5, 1.4752e-4, 1.539e-5, 7.96e-4]
} else {
    throw `start must be "offline", "thesis" or "linear", got "${start}"`;
};
let model = #{na: 3, nb: 2, lambda_f: lambda_f, p0_diag: param("p0", 100.0 / 7.0),
              theta0: theta0, adapt: param("adapt", true)};
if param("bounds", true) { model.d_sum_bounds = [10.0, 100.0]; model.u_sum_bounds = [0.0, 1.2]; }
// Beyond the thesis: `--set dead_band_comp_v=0.4` puts an inverse dead-band between the
// law and the valve (crates/control/src/deadband.rs; linear inside a tenth of the band),
// so the law and its estimator see a valve without a dead-band; the law is then limited
// to the valve's range minus the band.
let dead_band_comp_v = param("dead_band_comp_v", 0.0);
let u_max_v = 1.8 - dead_band_comp_v;
let cfg = #{n1: n1, n2: n2, nu: nu, lambda_c: lambda_c, lambda_r: lambda_r,
            u_limits: [-u_max_v, u_max_v], model: model};
if gate_band_v > 0.0 { cfg.gate_band = gate_band_v; }
let law = gpc(cfg);

let sp = steps([[0.0, 0.15], [0.5, 0.20], [3.0, 0.10], [6.0, 0.18], [9.0, 0.13],
                [12.0, 0.135]]);
let loop_opts = #{input: "u"};
if dead_band_comp_v > 0.0 { loop_opts.dead_band_comp = dead_band_comp_v; }
loop_siso("x", law, sp, loop_opts);

window("learning", 0.0, 2.9);
// Each window ends 0.3 s before the next step: GPC sees the set-point N2 samples (0.22 s)
// ahead and starts moving before a step, which is not a steady-state error.
window("step 3 s", 3.0, 5.7);
window("step 6 s", 6.0, 8.7);
window("step 9 s", 9.0, 11.7);
window("step 12 s", 12.0, 15.0);
record(["x", "v", "p_s", "p_i", "p_o"]);
