// Figs. 6-27 .. 6-30 (and, through --set k_env=6940, Figs. 6-36 and 6-37): adaptive
// SISO GPC of the contact force between the test station's piston and a set of springs.
//
// Thesis settings used as given: the `rig_spring` station (valve dead-band +-0.4 V,
// linear range +-1.8 V, 7 MPa), springs of 3404 N/m (two in tandem; one alone, 6940 N/m,
// with --set k_env=6940), T = 10 ms, the force model (6-22) (na = 3, nb = 2, forcing term
// h), tuning (6-25) N1 = 1, N2 = 35, Nu = 1, lambda_c = 0.1, lambda_r = 0.2,
// lambda_f = 0.99, 40 N held for the first 5 s (the rod kept against the springs), an
// off-line starting model, the sum of D kept in [0.04, 1] and the sum of U in [-1, 2];
// the same start and tuning on the stiffer spring.
//
// Choices where the text is silent (ours, documented):
// - The starting model: the off-line experiment on our station (`ident-rig.rhai --set
//   signal=f`, `hydrac identify --na 3 --nb 2`, 3404 N/m): a = (-2.3129, 1.8282, -0.5298),
//   b = (0.36553, 0.69863, 0.24734), h = -0.55096 (nrmse 1.2 %). (6-24) has
//   a = (-1.350, -0.0207, 0.369), b = (0.380, -0.635, 1.874), h = -0.0517: b0 within 4 % and
//   a similar sum of b's (1.31 against 1.62 N per V and sample), but different poles
//   (ours: 1.059 and a complex pair of radius 0.71; (6-24): 1.006, 0.80 and -0.46). Our
//   station's linearized model without the dead-band (`hydrac linearize --plant
//   rig_spring --input u --output f --env k=3404 --dt 0.01`) has a = (-2.2317, 1.6810,
//   -0.4493): poles 1 and a pair of radius 0.67. `--set start=thesis` starts from (6-24).
// - P0 = (1 / 7) I: the D sum starts at its upper bound.
// - `--set start=linear` (beyond the thesis, best-fig6-27) starts from `hydrac linearize
//   --plant rig_spring --input u --output f --dt 0.01`, the station on 3404 N/m without its
//   dead-band; `--set dead_band_comp_v=0.4` adds an inverse dead-band (see below).
// - Estimation gate in the dead-band (0.4 V), as for position (the text describes the
//   gate in section 6.1.3 and the force section keeps its devices); `--set gate_band_v=0`
//   turns it off.
// - The springs are one-sided (they push, never pull) and their free end is at x = 0.15 m;
//   the piston starts at rest 40 N into them (x = 0.15 + 40 / k_env), so the first 5 s
//   hold that preload.
// - Set-points: 40 N to 5 s, then 60 N, 30 N, 40 N (the 10 N step) and 80 N, each held
//   3 s. The thesis' levels are not in the text.
// - The loop sees newtons and volts; the controller knows the +-1.8 V range.
// - Sensor noise: none (`--set noise_f_n=...` adds seeded Gaussian noise, N).

let k_env = param("k_env", 3404.0);
let rig = plant("rig_spring");
rig.set("k_env", k_env);
rig.set("noise_f", param("noise_f_n", 0.0));
rig.set("dead_band_v", param("dead_band_v", 0.4));
rig.initial(#{x: 0.15 + 40.0 / k_env});
sample_time(0.01);
duration(param("duration_s", 17.0));
seed(1);

let n1 = param("n1", 1);
let n2 = param("n2", 35);
let nu = param("nu", 1);
let lambda_c = param("lambda_c", 0.1);
let lambda_r = param("lambda_r", 0.2);
let lambda_f = param("lambda_f", 0.99);
let gate_band_v = param("gate_band_v", 0.4);
let start = param("start", "offline");
let theta0 = if start == "thesis" {
    [-1.350, -0.0207, 0.369, 0.380, -0.635, 1.874, -0.0517]       // (6-24)
} else if start == "linear" {
    // hydrac's own (beyond the thesis): `hydrac linearize --plant rig_spring --input u
    // --output f --dt 0.01`, the station on the 3404 N/m springs without its dead-band.
    [-2.23165, 1.68098, -0.44933, 0.393966, 1.284092, 0.263793, 0.0]
} else if start == "offline" {
    [-2.3129, 1.8282, -0.5298, 0.36553, 0.69863, 0.24734, -0.55096]
} else {
    throw `start must be "offline", "thesis" or "linear", got "${start}"`;
};
let model = #{na: 3, nb: 2, lambda_f: lambda_f, p0_diag: param("p0", 1.0 / 7.0),
              theta0: theta0, adapt: param("adapt", true)};
if param("bounds", true) { model.d_sum_bounds = [0.04, 1.0]; model.u_sum_bounds = [-1.0, 2.0]; }
// Beyond the thesis: `--set dead_band_comp_v=0.4` puts an inverse dead-band between the
// law and the valve (crates/control/src/deadband.rs), as in fig6-6.rhai; the law is then
// limited to the valve's range minus the band.
let dead_band_comp_v = param("dead_band_comp_v", 0.0);
let u_max_v = 1.8 - dead_band_comp_v;
let cfg = #{n1: n1, n2: n2, nu: nu, lambda_c: lambda_c, lambda_r: lambda_r,
            u_limits: [-u_max_v, u_max_v], model: model};
if gate_band_v > 0.0 { cfg.gate_band = gate_band_v; }
let law = gpc(cfg);

let sp = steps([[0.0, 40.0], [5.0, 60.0], [8.0, 30.0], [11.0, 40.0], [14.0, 80.0]]);
let loop_opts = #{input: "u"};
if dead_band_comp_v > 0.0 { loop_opts.dead_band_comp = dead_band_comp_v; }
loop_siso("f", law, sp, loop_opts);

window("preload", 0.0, 4.6);
// Each window ends 0.4 s before the next step (N2 = 35 samples of preview).
window("step 5 s", 5.0, 7.6);
window("step 8 s", 8.0, 10.6);
window("step 11 s", 11.0, 13.6);
window("step 14 s", 14.0, 17.0);
record(["x", "v", "f", "p_s", "p_i", "p_o"]);
