// Figs. 5-25 .. 5-27: Cartesian force control in x and y with one MIMO adaptive GPC on
// (fx, fy) driving both links, starting with no model of the plant.
//
// Thesis settings used as given: Table 4-1 arm, T = 1 ms, spool limits +-5 mm, an
// environment along x and one along y with m_e = 0, d_e = 80 N s/m, k_e = 5000 N/m, models
// (5-11) (na = 6, nb = 5 per input, forcing terms h1, h2) started at a = 0, b_110 = b_120 =
// b_210 = b_220 = 1, other b's 0, tuning for both channels N1 = 1, N2 = 17, Nu = 1,
// lambda_c = 1, lambda_r = 0.35, lambda_f = 0.99, and the U-D regularization (3-22).
//
// Choices where the text is silent (ours):
// - The start: fig5-2.rhai's pose (theta1 = 70 deg, theta2 = -100 deg), both links now
//   controlled, each environment attached to the tip (contact = 2, the linear (2-18)) with
//   its rest surface at the start (0 N), as in fig5-2.rhai.
// - Estimator start P0 = 1e7 I, for fig5-2.rhai's reasons. The (3-22) caps bound each d_i,
//   which is in units of its parameter squared, so we set each to the square of its
//   parameter's scale: c_i = P0 for the b's (N per m of spool, ~1e3) and h, c_i = 1 for the
//   six a's (dimensionless polynomial coefficients of order 1). With c_i = P0 for the a's
//   too, every hold winds the a's up to a variance of 1e7, and the first samples of the
//   next step move them by whole units: measured, the post-learning steps then overshoot
//   up to 51.6 % and a step in one channel moves the other by up to 98 N (with the
//   simultaneous learning steps of the earlier set-points). --set dcap_a=1e7 restores equal
//   caps. (The SISO force scripts keep equal caps: fig5-2.rhai with c_i = 1 for its three
//   a's overshoots 481 %, its a's being those of a near triple integrator where small
//   errors matter, so this choice is made for the 19-parameter models only.)
// - Set-points: during learning (0 .. 3.9 s) the channels step in turn, each while the
//   other holds, so each input's effect on both forces is seen on its own and the
//   cross-coupling b's of (5-11) are identified: fx 100 N at 0.5 s, fy 100 N at 1 s, fx
//   150 N at 2 s, fy 50 N at 2.5 s, fx 100 N at 3 s, fy 100 N at 3.5 s. (With both
//   channels stepping together at 0.5 s, u1 and u2 move together and the cross b's are
//   weakly determined.) Measured with this design (`--set dcap_a=C`): c_i = 0.3, 0.5, 1,
//   2, 3 for the a's give worst post-learning overshoots of 5.03, 4.78, 10.78, 6.45 and
//   4.85 % (the fy step down at 6 s or the fx step down at 8 s); c_i = 1 is kept for the
//   scale argument above, not picked from the sweep. After
//   learning, fx 200 N at 4 s and 100 N at 8 s, fy 50 N at 6 s and 150 N at 10 s: one
//   channel steps while the other holds, so the coupling shows.
// - Coulomb friction as fig4-2.rhai.
// - `--set no_overshoot=1` (beyond the thesis, for hydrac's best-fig5-25; 0, the default,
//   is the thesis' law): the constraint `y_no_overshoot` on both channels, so no predicted
//   force t+1 .. t+no_overshoot_n2 (0 = up to N2) may pass its set-point beyond the
//   set-point's last change, with `no_overshoot_margin_n` N of room (default 0: the model
//   here has no sensor noise to make room for). The two-input plan is solved exactly
//   (crates/control/src/gpc/qp.rs). best-fig5-25 uses no_overshoot_n2 = 8, the shortest
//   of 3, 5, 8, 10, 12, 15, 17 that met its criterion at dcap_a = 1 (measured: worst
//   overshoot 0.0078 %, coupling fy 3.73 N and fx 1.41 N against the thesis' tuning's 4.38
//   and 1.55 N; 3 and 5 removed the overshoot too but coupled fy by 5.39 and 5.88 N, and
//   17 = N2 coupled fy 5.06 N, fx 2.86 N and slowed the steps, step IAE 2.56 against
//   1.45 N s: with Nu = 1 the prediction holds the command, and on the integrating
//   spool-to-force path a bound out to N2 holds every approach back). The margin was not
//   swept for the choice (with no_overshoot_n2 = 17, 0.5 N let 0.50 and 1.0 % through).

let arm = plant("arm");
arm.initial(#{theta1: 70.0, theta2: -100.0});
let coulomb_n = param("coulomb_n", 50.0);
arm.set("coulomb1", coulomb_n);
arm.set("coulomb2", coulomb_n);
let contact = param("contact", 2.0);
let k_ex = param("k_ex", 5000.0);
arm.set("contact_x", contact);
arm.set("wall_x", 1.20805);
arm.set("kx", k_ex);
arm.set("dx", param("d_ex", 80.0));
arm.set("mx", 0.0);
arm.set("contact_y", contact);
arm.set("wall_y", 0.43969);
arm.set("ky", k_ex);
arm.set("dy", param("d_ex", 80.0));
arm.set("my", 0.0);
sample_time(0.001);
duration(param("duration_s", 12.0));
seed(1);

let nu = param("nu", 1);
let n1 = param("n1", 1);
let n2 = param("n2", 17);
let lambda_c = param("lambda_c", 1.0);
let lambda_r = param("lambda_r", 0.35);
let lambda_f = param("lambda_f", 0.99);
let t_filter = param("t_filter", 0.0);      // beyond the thesis; 0 = none
let p0 = param("p0", 1.0e7);
let dcap = param("dcap", p0);               // (3-22) caps c_i of the b's and h; 0 = off
let dcap_a = param("dcap_a", 1.0);          // (3-22) caps c_i of the six a's
let model = #{na: 6, nb: 5, lambda_f: lambda_f, p0_diag: p0};
if dcap > 0.0 {
    let caps = [];
    for i in 0..6 { caps.push(dcap_a); }
    for i in 6..19 { caps.push(dcap); }
    model.d_cap = caps;
}
let ch_x = #{n1: n1, n2: n2, lambda_c: lambda_c, lambda_r: lambda_r, model: model};
let ch_y = #{n1: n1, n2: n2, lambda_c: lambda_c, lambda_r: lambda_r, model: model};
if t_filter != 0.0 { ch_x.t_filter = [t_filter]; ch_y.t_filter = [t_filter]; }
// Beyond the thesis: the no-overshoot constraint on both forces (see the header).
if param("no_overshoot", 0) != 0 {
    let nc = param("no_overshoot_n2", 0);
    let bound = #{y_no_overshoot: true, y_no_overshoot_margin: param("no_overshoot_margin_n", 0.0)};
    if nc > 0 { bound.y_no_overshoot_n2 = nc; }
    ch_x.constraints = bound;
    ch_y.constraints = bound;
}

let sp_x = steps([[0.0, 0.0], [0.5, 100.0], [2.0, 150.0], [3.0, 100.0], [4.0, 200.0], [8.0, 100.0]]);
let sp_y = steps([[0.0, 0.0], [1.0, 100.0], [2.5, 50.0], [3.5, 100.0], [6.0, 50.0], [10.0, 150.0]]);
loop_mimo(["fx", "fy"], mimo_gpc(#{nu: nu, u_limits: [-0.005, 0.005], channels: [ch_x, ch_y]}),
          [sp_x, sp_y], #{inputs: ["u1", "u2"]});

window("learning", 0.0, 3.9);
window("x step 4 s", 4.0, 5.9);
window("y step 6 s", 6.0, 7.9);
window("x step 8 s", 8.0, 9.9);
window("y step 10 s", 10.0, 12.0);
record(["theta1", "theta2", "x", "y", "fx", "fy", "p_i1", "p_o1", "p_i2", "p_o2"]);
