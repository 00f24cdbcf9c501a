// Fig. 4-2 / 4-3 (and, through --set, Table 4-3's Figs. 4-4 .. 4-8): a SISO adaptive GPC
// steps link 2 of the two-link arm, starting with no model of the plant.
//
// Thesis settings used as given: Table 4-1 arm, T = 1 ms, start theta1 = 60 deg,
// theta2 = -60 deg, no payload, spool displacement as the command (limit +-5 mm), model
// (4-4) (na = 3, nb = 2, forcing term h) started at (4-8a) a = 0, b0 = 1, h = 0, tuning
// (4-8b) N1 = 1, N2 = 40, Nu = 1, lambda_c = 1000, lambda_r = 0.4, lambda_f = 0.99.
//
// Choices where the text is silent (ours, documented):
// - Link 1 is held rigidly (`lock1`, default 1; its spool is also held at 0). (4-7) is the
//   z-transform of (4-2) = (2-16), the transfer function of a single link with the other
//   link fixed, so the estimates can only be compared with (4-7) on that plant. Measured
//   (`ident-link2-prbs.rhai`: open-loop-like PRBS on u2 around -60 deg, batch least
//   squares on the log with `hydrac identify`): with link 1 locked the arm's own third-order ARX model is (4-7)
//   within 1 % (a) and 9 % (b); with link 1 free but hydraulically locked by its
//   closed-centre valve (`--set lock1=0`, the compliant cylinder couples the links) it
//   is not: b0 +98 %, b1 +82 %.
// - The set-points: steps of different sizes and both directions, the first at 0.5 s
//   while the model is still being learnt; the later ones, from t = 2.2 s, are the ones
//   the "no overshoot, no offset" claim is checked on. The first of them is at 2.2 s, not
//   2 s, because GPC starts moving N2 = 40 samples before a step: a step at 2 s would put
//   its saturated start (spool at the 5 mm limit, far from the linear model) in the last
//   40 samples the estimator has seen at t = 2 s, where the estimates are checked.
// - Coulomb friction: the plant crate's default (50 N per cylinder, 5 mm/s smoothing);
//   change it with --set coulomb_n=...
// - Estimation gating: none (the thesis' chapter 4 gates nothing). `--set gate_band_m=B`
//   switches the estimator off while |u| < B m (the chapter-6 dead-band device); measured
//   worse at every band from 0.1 um to 0.5 mm (see the report), so it stays off.
// - The loop sees radians (scale pi/180; the log stays in degrees): the thesis' (4-7) is
//   in rad per metre of spool, and lambda_c = 1000 weighs spool increments in metres
//   against errors in radians.
// - `--set no_overshoot=1` (beyond the thesis, for hydrac's best-* entries; 0, the default,
//   is the thesis law): the same law run as the `gpc` kind (SISO GPC (3-8); it equals the
//   one-channel mimo_gpc step for step) with the constraint `y_no_overshoot`: no predicted
//   angle over N1..N2 may pass the set-point beyond its last change, within
//   `no_overshoot_margin_deg` (room for sensor noise). The bound moves with the set-point
//   (crates/control/src/gpc/qp.rs): Fig. 4-2's "no overshoot" made a constraint.
// - `--set lambda_f_after=L` (beyond the thesis, for the best-noise entry; 0, the default,
//   keeps lambda_f for the whole run as the thesis does): at t = `lambda_f_after_s`
//   (default 1.0 s, after the first learning step) the forgetting factor becomes L. With
//   L = 1 the estimator stops forgetting once the (4-8a) start and the first saturated
//   step have been forgotten: the plant of this run does not change, so forgetting after
//   that only lets the sensor noise of the latest ~1/(1 - lambda_f) samples move the
//   model, and with L = 1 the covariance cannot wind up while the arm rests. The price is
//   that the model no longer tracks a plant change (a plant-change run would keep L < 1).
// - `--set dither_mm=A` (beyond the thesis, for best-fig4-2; 0, the default, is the thesis
//   loop): persistent excitation, a seeded +-A mm PRBS added to the law's spool command
//   until `dither_until_s`, the estimator regressing on the command with it (the loop
//   option `dither`, docs/scenarios.md). The thesis' closed-loop steps alone leave the split
//   of the b's weakly determined at 2 s (see the report's fig4-2); the textbook cure is to
//   excite the loop. best-fig4-2 uses 0.6 mm until 2 s, a new bit every sample: the
//   smallest amplitude measured to keep the 2 s estimates within 10 % of (4-7) at N2 = 35,
//   40 and 45 on dither seeds 1-5 with a margin (the report's best-fig4-2 gives the sweep).
//   The dither runs from t = 0 (the loop option has no start time).

let arm = plant("arm");
arm.initial(#{theta1: 60.0, theta2: -60.0});
arm.set("payload_kg", 0.0);
arm.set("lock1", param("lock1", 1));
// Sensor noise on the joint angles, deg (default 0, as the thesis' simulation; Fig. 4-8's
// report entry runs the standard and the lambda_f = 0.95 setting with 0.01 deg to measure
// "more sensitive to errors").
arm.set("noise_theta", param("noise_theta_deg", 0.0));
let coulomb_n = param("coulomb_n", 50.0);
arm.set("coulomb1", coulomb_n);
arm.set("coulomb2", coulomb_n);

sample_time(0.001);
duration(param("duration_s", 10.0));
// The noise seed (1 for every report run; other seeds check that a result is not one draw's luck).
seed(param("noise_seed", 1));

let n1 = param("n1", 1);
let n2 = param("n2", 40);
let nu = param("nu", 1);
let lambda_c = param("lambda_c", 1000.0);
let lambda_r = param("lambda_r", 0.4);
let lambda_f = param("lambda_f", 0.99);
// Beyond the thesis: a T-filter C = 1 + t_filter q^-1 (0 = none, the thesis' choice).
let t_filter = param("t_filter", 0.0);
let tf = if t_filter != 0.0 { [t_filter] } else { [] };
// With t_filter_est = 1 the estimator is fed the T-filtered y/T, u/T (Clarke, Mohtadi &
// Tuffs 1987) instead of the raw data (0, the default: the predictor alone is filtered).
let t_filter_est = param("t_filter_est", 0) != 0;
// Initial covariance P0 = p0 * I (not stated in the thesis; 1000 is our default) and the
// U-D regularization (3-22) d_i = min(c_i, d_i) with every c_i = dcap (no value in the
// thesis; 0 = off).
let p0 = param("p0", 1000.0);
let dcap = param("dcap", 0.0);
let model = #{na: 3, nb: 2, lambda_f: lambda_f, p0_diag: p0};
if dcap > 0.0 { model.d_cap = [dcap, dcap, dcap, dcap, dcap, dcap, dcap]; }
// The law is SISO GPC (3-8), run as a one-channel `mimo_gpc`: (3-12) with one output and
// one input is (3-8), and the control crate's tests show it equals the `gpc` kind step for
// step (the scripts were written when `gpc` still held on a b0 sign flip, which stalled
// the (4-8a) start; it no longer does). Model (4-4): na = 3, nb = 2, h.
let gate_band_m = param("gate_band_m", 0.0);
let cfg = #{nu: nu, u_limits: [-0.005, 0.005], channels: [#{n1: n1, n2: n2, lambda_c: lambda_c,
    lambda_r: lambda_r, t_filter: tf, t_filter_estimation: t_filter_est, model: model}]};
if gate_band_m > 0.0 { cfg.gate_band = gate_band_m; }
// Beyond the thesis: the no-overshoot constraint (see the header).
let no_overshoot = param("no_overshoot", 0) != 0;
let margin = param("no_overshoot_margin_deg", 0.0) * PI() / 180.0;
// The constraint horizon: the bound covers t+1 .. t+no_overshoot_n2 (0 = up to N2).
let nc = param("no_overshoot_n2", 0);
let nc = if nc > 0 { nc } else { () };
let law = if no_overshoot {
    let g = #{n1: n1, n2: n2, nu: nu, lambda_c: lambda_c, lambda_r: lambda_r, t_filter: tf,
        t_filter_estimation: t_filter_est, u_limits: [-0.005, 0.005], model: model,
        constraints: #{y_no_overshoot: true, y_no_overshoot_margin: margin, y_no_overshoot_n2: nc}};
    if gate_band_m > 0.0 { g.gate_band = gate_band_m; }
    gpc(g)
} else {
    mimo_gpc(cfg)
};

// Learning: +-5 deg steps around -60 deg (0.5 .. 2.2 s), so the model learnt by t = 2 s is
// the one at the operating point of (4-7). Then steps of 20, 20, 10 and 20 deg in both
// directions, inside the joint range [-125, -35] deg and at least 20 deg from its stops.
let sp = steps([[0.0, -60.0], [0.5, -65.0], [1.0, -55.0], [1.5, -60.0],
                [2.2, -80.0], [4.0, -60.0], [6.0, -70.0], [8.0, -90.0]]);
// Beyond the thesis (best-fig4-2): `--set dither_mm=A` adds a seeded +-A mm PRBS to the
// law's spool command until `dither_until_s` (default 2 s), a new bit every
// `dither_clock` samples (default 1), seed `dither_seed` (default 1); the law's estimator
// regresses on the command with the dither. 0, the default, is the thesis loop.
let loop_opts = #{input: "u2", scale: PI() / 180.0};
let dither_mm = param("dither_mm", 0.0);
if dither_mm > 0.0 {
    loop_opts.dither = #{amplitude: dither_mm * 1e-3, until_s: param("dither_until_s", 2.0),
        seed: param("dither_seed", 1), clock_samples: param("dither_clock", 1)};
}
loop_siso("theta2", law, sp, loop_opts);
// Beyond the thesis: the forgetting factor after learning (see the header).
let lambda_f_after = param("lambda_f_after", 0.0);
let lambda_f_after_s = param("lambda_f_after_s", 1.0);
if lambda_f_after > 0.0 {
    // The `gpc` kind names it lambda_f, the one-channel mimo_gpc lambda_f[0].
    let name = if no_overshoot { "lambda_f" } else { "lambda_f[0]" };
    at(lambda_f_after_s, set_controller("theta2", name, lambda_f_after));
}
hold("u1", 0.0);

window("learning", 0.0, 1.9);
// Each step's window ends 0.1 s before the next step: GPC sees the set-point N2 samples
// ahead and starts moving before a step, which is not a steady-state error.
window("step 2.2 s", 2.2, 3.9);
window("step 4 s", 4.0, 5.9);
window("step 6 s", 6.0, 7.9);
window("step 8 s", 8.0, 10.0);
record(["theta1", "theta2", "omega2", "p_i2", "p_o2"]);
