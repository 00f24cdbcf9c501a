// Figs. 4-14 / 4-15: both links stepped at the same time, each by its own SISO adaptive GPC
// (no model of the other link, so the coupling between the links is a disturbance to each).
//
// Thesis settings used as given: Table 4-1 arm, T = 1 ms, start theta1 = 60 deg,
// theta2 = -60 deg, no payload, spool limit +-5 mm; link 2 as fig4-2.rhai, model (4-4) from
// (4-8a), tuning (4-8b) N1 = 1, N2 = 40, Nu = 1, lambda_c = 1000, lambda_r = 0.4,
// lambda_f = 0.99; link 1 model from (4-9a) (the same zero start), tuning (4-9b) N1 = 1,
// N2 = 60, Nu = 1, lambda_c = 3000, lambda_r = 0.4, lambda_f = 0.99.
//
// Choices where the text is silent (ours, documented):
// - The set-points: both links get +-5 deg learning steps at the same instants
//   (0.5 .. 2.2 s), then simultaneous steps at 2.2 s and 8 s, and in between one link at a
//   time (link 1 at 5 s, link 2 at 6.5 s) while the other holds its angle, so that the
//   "small fluctuations during the steady state" the thesis puts down to the interaction
//   can be measured on the link at rest.
// - Both links free (neither locked), friction as fig4-2.rhai; the loops see radians and
//   the laws run as one-channel mimo_gpc (see fig4-2.rhai).
// - `--set no_overshoot=1` (beyond the thesis, for hydrac's best-* entries; 0, the default,
//   is the thesis law): the same law run as the `gpc` kind (SISO GPC (3-8); it equals the
//   one-channel mimo_gpc step for step) with the constraint `y_no_overshoot`: no predicted
//   angle of either link over its N1..N2 may pass the set-point beyond its last change, within
//   `no_overshoot_margin_deg` (room for sensor noise). The bound moves with the set-point
//   (crates/control/src/gpc/qp.rs): Fig. 4-2's "no overshoot" made a constraint.
// - `--set dither_mm=A` (beyond the thesis; 0, the default, is the thesis loop): a seeded
//   +-A mm PRBS added to both links' spool commands until `dither_until_s` (default 2.2 s,
//   the end of learning), the estimators regressing on the commands with it (the loop
//   option `dither`, docs/scenarios.md; either law kind). Each link has its own seed
//   (`dither_seed1`, default 1; `dither_seed2`, default 2), so the two PRBS are
//   independent: the learning steps move u1 and u2 together, and only an excitation that
//   is uncorrelated between the inputs lets each estimator tell its own input's effect
//   from the other link's reaction (see the fig4-14 report text).
// - `--set na_theta1=N --set nb_theta1=M` (and `na_theta2`, `nb_theta2`; beyond the thesis when
//   changed): the order of each link's model, A of order na and B with nb + 1 coefficients
//   (plus h). The defaults, 3 and 2 on both links, are (4-4) / (4-9a), so the thesis runs
//   are unchanged. Link 1's response with link 2 hydraulically coupled is fifth order, so
//   the report's fig4-14 measures link 1 at (4, 3), (5, 4) and (6, 5) and both links at
//   (5, 4) against the thesis' third-order models.

let arm = plant("arm");
arm.initial(#{theta1: 60.0, theta2: -60.0});
arm.set("payload_kg", 0.0);
let coulomb_n = param("coulomb_n", 50.0);
arm.set("coulomb1", coulomb_n);
arm.set("coulomb2", coulomb_n);
sample_time(0.001);
duration(param("duration_s", 11.0));
seed(1);

let n1 = param("n1", 1);
let nu = param("nu", 1);
let n2_theta1 = param("n2_theta1", 60);
let n2_theta2 = param("n2_theta2", 40);
let lambda_c_theta1 = param("lambda_c_theta1", 3000.0);
let lambda_c_theta2 = param("lambda_c_theta2", 1000.0);
let lambda_r = param("lambda_r", 0.4);
let lambda_f = param("lambda_f", 0.99);
// Beyond the thesis: the no-overshoot constraint (see the header).
let no_overshoot = param("no_overshoot", 0) != 0;
let margin = param("no_overshoot_margin_deg", 0.0) * PI() / 180.0;
// The constraint horizon: the bound covers t+1 .. t+no_overshoot_n2 (0 = up to N2).
let nc = param("no_overshoot_n2", 0);
let nc = if nc > 0 { nc } else { () };
// Model orders (beyond the thesis when changed, see the header; the defaults are (4-4)'s
// na = 3, nb = 2 on both links, the thesis' (4-9a) for link 1).
let na_theta1 = param("na_theta1", 3);
let nb_theta1 = param("nb_theta1", 2);
let na_theta2 = param("na_theta2", 3);
let nb_theta2 = param("nb_theta2", 2);
let law = |n2, lc, na, nb| if no_overshoot {
    gpc(#{n1: n1, n2: n2, nu: nu, lambda_c: lc, lambda_r: lambda_r, u_limits: [-0.005, 0.005],
        model: #{na: na, nb: nb, lambda_f: lambda_f},
        constraints: #{y_no_overshoot: true, y_no_overshoot_margin: margin, y_no_overshoot_n2: nc}})
} else {
    mimo_gpc(#{nu: nu, u_limits: [-0.005, 0.005], channels: [#{n1: n1,
        n2: n2, lambda_c: lc, lambda_r: lambda_r, model: #{na: na, nb: nb, lambda_f: lambda_f}}]})
};

let sp1 = steps([[0.0, 60.0], [0.5, 65.0], [1.0, 55.0], [1.5, 60.0],
                 [2.2, 70.0], [5.0, 55.0], [8.0, 65.0]]);
let sp2 = steps([[0.0, -60.0], [0.5, -65.0], [1.0, -55.0], [1.5, -60.0],
                 [2.2, -80.0], [6.5, -65.0], [8.0, -75.0]]);
// Beyond the thesis: the independent dither of both links (see the header).
let dither_mm = param("dither_mm", 0.0);
let dither_until_s = param("dither_until_s", 2.2);
let opts = |input, seed| {
    let o = #{input: input, scale: PI() / 180.0};
    if dither_mm > 0.0 {
        o.dither = #{amplitude: dither_mm * 1e-3, until_s: dither_until_s, seed: seed};
    }
    o
};
loop_siso("theta1", law.call(n2_theta1, lambda_c_theta1, na_theta1, nb_theta1), sp1,
          opts.call("u1", param("dither_seed1", 1)));
loop_siso("theta2", law.call(n2_theta2, lambda_c_theta2, na_theta2, nb_theta2), sp2,
          opts.call("u2", param("dither_seed2", 2)));

window("learning", 0.0, 2.1);
// Each step's window ends 0.1 s before the next step (GPC anticipates a step N2 samples).
window("step 2.2 s", 2.2, 4.9);
window("step 8 s", 8.0, 11.0);
// Only one link moves: its step is scored here, and the other link's error here is the
// coupling disturbance.
window("link 1 moves", 5.0, 6.4);
window("link 2 moves", 6.5, 7.9);
record(["theta1", "theta2", "omega1", "omega2", "p_i1", "p_o1", "p_i2", "p_o2"]);
