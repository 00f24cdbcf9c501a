//! Linearization at an operating point: the closed-form transfer functions of chapters 2
//! and 6 and their numerical counterparts from finite differences of the state equations.
//!
//! **Closed forms.** (2-16)/(2-17) joint angle and velocity, (2-33) contact force of one
//! link with the other locked, (2-15) both angles, (2-43) tip position, (2-46) contact
//! forces, (2-51) hybrid force/position, and the rig's (6-6), (6-7), (6-20). The MIMO forms
//! are computed by polynomial matrix algebra from their defining equations, clearing the
//! line factors `Phi_i = C_i s + K_pi` row by row: with
//! `M_i(s) = Phi_i (row i of H(s)) + (A_Ii^2 + A_Oi^2) J_i^2 s e_i` and
//! `a_i = K_ui (A_Ii + A_Oi) J_i`, (2-43) is `J adj(M) diag(a) / det M`, (2-46) is
//! `diag(e) adj(N) diag(a) / det N` with `N = M J^-1 + Phi J^T diag(e_x, e_y)`, and
//! (2-51) is `diag(e_x, 1) adj(W) diag(a) / det W` with `W = M J^-1 + Phi J^T diag(e_x, 0)`
//! (the thesis' N1..N4, W1..W4).
//!
//! **Numerical linearization, thesis reduction ([`Method::Numeric`]).** The closed forms
//! describe a simplified model, and the finite differences are taken of the state
//! equations of exactly that model, so that both agree to round-off:
//! 1. the joints not driven are locked (SISO: only joint `j` moves, `H_jj` is its inertia);
//! 2. the inertia `M`, the cylinder factors `J_i`, the Jacobian `P` are frozen at the
//!    operating angles (`T_i = f_ei J_i(theta_hat)`, (2-7c)); Coriolis terms vanish at zero
//!    speed, and the derivatives of gravity and of the geometry are dropped, as in (2-3);
//! 3. Coulomb friction is dropped (2-20);
//! 4. the valve is the `x_v > 0` branch of (2-4) with exact roots, evaluated at the
//!    symmetric pressures with the same load pressure, `P_I' = (P_s + P_r + P_L)/2`,
//!    `P_O' = (P_s + P_r - P_L)/2`: there the slopes of (2-4a,b) are exactly `K_u` and
//!    `K_p` of (2-10c);
//! 5. the environment is the bilateral linear (2-18) about the operating point.
//!
//! The model's state is `[theta, omega, p_i, p_o]` per moving joint; its Jacobians come from
//! central differences, the unobservable mean-pressure mode (eigenvalue `-K_p/C`) is removed
//! by a Krylov minimal realization, and the Faddeev-LeVerrier recursion gives the transfer
//! function. [`Method::NumericFull`] instead differentiates the simulator's own vector field
//! (all couplings, gravity, friction slope, smooth valve) at the given state: the real local
//! model, which differs from the thesis' forms by design.

use nalgebra::DMatrix;

use crate::arm::{check_angle, Arm, ARM_STATE_NAMES};
use crate::contact::ContactAxis;
use crate::poly::{adj2, det2, mul, scale, Poly, PolyMat2, Tf};
use crate::rig::Rig;
use crate::valve::Branch;
use crate::{PlantError, Result};

/// A continuous or discrete state-space model `x' = A x + B u`, `y = C x + D u`.
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpace {
    /// State matrix.
    pub a: DMatrix<f64>,
    /// Input matrix.
    pub b: DMatrix<f64>,
    /// Output matrix.
    pub c: DMatrix<f64>,
    /// Feedthrough matrix.
    pub d: DMatrix<f64>,
}

/// How to linearize.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// The thesis' closed-form transfer functions.
    Closed,
    /// Finite differences of the thesis-reduced state equations (module doc).
    Numeric,
    /// Finite differences of the full simulator vector field.
    NumericFull,
}

impl Method {
    /// Parses `closed`, `numeric` or `numeric-full`.
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "closed" => Ok(Method::Closed),
            "numeric" => Ok(Method::Numeric),
            "numeric-full" => Ok(Method::NumericFull),
            _ => Err(PlantError::UnknownName {
                kind: "method",
                name: name.into(),
                valid: "closed, numeric, numeric-full".into(),
            }),
        }
    }
}

/// Faddeev-LeVerrier: transfer function `C adj(sI - A) B / det(sI - A) + D` of a SISO model.
pub fn ss_to_tf(ss: &StateSpace) -> Tf {
    let n = ss.a.nrows();
    let d0 = ss.d[(0, 0)];
    if n == 0 {
        return Tf::new(vec![d0], vec![1.0]);
    }
    let id = DMatrix::<f64>::identity(n, n);
    let mut den = vec![1.0; n + 1];
    let mut num = vec![0.0; n + 1];
    let mut mk = id.clone();
    for k in 1..=n {
        // adj(sI - A) = sum_{k=1..n} M_{k} s^{n-k}, M_1 = I, M_{k+1} = A M_k + c_k I.
        num[k] = (&ss.c * &mk * &ss.b)[(0, 0)];
        let am = &ss.a * &mk;
        let ck = -am.trace() / k as f64;
        den[k] = ck;
        mk = am + &id * ck;
    }
    // Coefficients below 1e-12 of their natural scale (`|A|^k` for the denominator,
    // `|C| |A|^(k-1) |B|` for the numerator) are round-off of structural zeros: cleared, so
    // that exact pole-zero cancellations at s = 0 and the relative degree survive.
    let na = ss.a.norm();
    let nb = ss.b.norm() * ss.c.norm();
    for k in 1..=n {
        if den[k].abs() < 1e-12 * na.powi(k as i32) {
            den[k] = 0.0;
        }
        if num[k].abs() < 1e-12 * nb * na.powi(k as i32 - 1) {
            num[k] = 0.0;
        }
    }
    let num: Poly = (0..=n).map(|i| num[i] + d0 * den[i]).collect();
    Tf::new(num, den)
}

/// Orthonormal basis of the smallest `A`-invariant subspace containing the columns of `v0`
/// (a Krylov space built vector by vector with twice-repeated Gram-Schmidt; a candidate is
/// rejected when its residual is below `tol` times its norm).
fn krylov_basis(a: &DMatrix<f64>, v0: &DMatrix<f64>, tol: f64) -> DMatrix<f64> {
    let n = a.nrows();
    let mut basis: Vec<nalgebra::DVector<f64>> = Vec::new();
    let mut queue: std::collections::VecDeque<nalgebra::DVector<f64>> =
        v0.column_iter().map(|c| c.into_owned()).collect();
    while let Some(mut v) = queue.pop_front() {
        if basis.len() == n {
            break;
        }
        let norm0 = v.norm();
        if norm0 == 0.0 {
            continue;
        }
        for _ in 0..2 {
            for q in &basis {
                let p = q.dot(&v);
                v -= q * p;
            }
        }
        let r = v.norm();
        if r > tol * norm0 {
            let q = v / r;
            queue.push_back(a * &q);
            basis.push(q);
        }
    }
    let mut out = DMatrix::<f64>::zeros(n, basis.len());
    for (j, q) in basis.iter().enumerate() {
        out.set_column(j, q);
    }
    out
}

/// Minimal realization of a SISO model: keeps the controllable, then the observable part.
/// States should be scaled to comparable magnitudes first.
pub fn minimal_realization(ss: &StateSpace, tol: f64) -> StateSpace {
    let v = krylov_basis(&ss.a, &ss.b, tol);
    let a1 = v.transpose() * &ss.a * &v;
    let b1 = v.transpose() * &ss.b;
    let c1 = &ss.c * &v;
    let w = krylov_basis(&a1.transpose(), &c1.transpose(), tol);
    StateSpace {
        a: w.transpose() * &a1 * &w,
        b: w.transpose() * &b1,
        c: &c1 * &w,
        d: ss.d.clone(),
    }
}

/// A vector function `f(x, u)` of states and inputs, as the finite differences see it.
type VecFn<'a> = &'a dyn Fn(&[f64], &[f64]) -> Vec<f64>;

/// Central-difference Jacobians of `f(x, u)` (n outputs) at `(x0, u0)`, steps `hx`, `hu`.
fn fd_jacobian(
    f: VecFn<'_>,
    x0: &[f64],
    u0: &[f64],
    hx: &[f64],
    hu: &[f64],
) -> (DMatrix<f64>, DMatrix<f64>) {
    let m = f(x0, u0).len();
    let mut jx = DMatrix::<f64>::zeros(m, x0.len());
    let mut ju = DMatrix::<f64>::zeros(m, u0.len());
    for i in 0..x0.len() {
        let (mut xp, mut xm) = (x0.to_vec(), x0.to_vec());
        xp[i] += hx[i];
        xm[i] -= hx[i];
        let (fp, fm) = (f(&xp, u0), f(&xm, u0));
        for r in 0..m {
            jx[(r, i)] = (fp[r] - fm[r]) / (2.0 * hx[i]);
        }
    }
    for i in 0..u0.len() {
        let (mut up, mut um) = (u0.to_vec(), u0.to_vec());
        up[i] += hu[i];
        um[i] -= hu[i];
        let (fp, fm) = (f(x0, &up), f(x0, &um));
        for r in 0..m {
            ju[(r, i)] = (fp[r] - fm[r]) / (2.0 * hu[i]);
        }
    }
    (jx, ju)
}

/// Linearizes `x' = f(x, u)`, `y = g(x, u)` by central differences, scales states by
/// `scale_x` (so that `x = scale_x * z`), and returns the model in the scaled states
/// (same transfer functions).
fn numeric_ss(
    f: VecFn<'_>,
    g: VecFn<'_>,
    x0: &[f64],
    u0: &[f64],
    scale_x: &[f64],
    scale_u: &[f64],
) -> StateSpace {
    let hx: Vec<f64> = scale_x.iter().map(|s| 1e-6 * s).collect();
    let hu: Vec<f64> = scale_u.iter().map(|s| 1e-6 * s).collect();
    let (a, b) = fd_jacobian(f, x0, u0, &hx, &hu);
    let (c, d) = fd_jacobian(g, x0, u0, &hx, &hu);
    let t = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(scale_x));
    let tinv = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
        scale_x.len(),
        scale_x.iter().map(|s| 1.0 / s),
    ));
    StateSpace {
        a: &tinv * a * &t,
        b: &tinv * b,
        c: c * &t,
        d,
    }
}

/// Tolerance of the Krylov rank decisions in [`minimal_realization`].
const MINREAL_TOL: f64 = 1e-7;

/// SISO transfer function of a (scaled) model, input `i`, output `o`, made minimal.
fn siso_tf(ss: &StateSpace, o: usize, i: usize) -> (Tf, StateSpace) {
    let sub = StateSpace {
        a: ss.a.clone(),
        b: ss.b.columns(i, 1).into_owned(),
        c: ss.c.rows(o, 1).into_owned(),
        d: ss.d.view((o, i), (1, 1)).into_owned(),
    };
    let min = minimal_realization(&sub, MINREAL_TOL);
    (ss_to_tf(&min), min)
}

// ---------------------------------------------------------------------------------------
// Arm
// ---------------------------------------------------------------------------------------

/// An operating point of the arm: angles, line pressures and spools.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmOperatingPoint {
    /// Joint angles, rad.
    pub theta_rad: [f64; 2],
    /// `[p_i1, p_o1, p_i2, p_o2]`, Pa.
    pub pressures_pa: [f64; 4],
    /// Spool displacements, m (0: centred, `K_p = 0`).
    pub spool_m: [f64; 2],
}

impl ArmOperatingPoint {
    /// Builds an operating point from angles in degrees (checked against the joint limits)
    /// and optional pressures; missing pressures are the static equilibrium of
    /// [`Arm::equilibrium_pressures`] (with one of a pair given, the other follows from the
    /// same force balance).
    pub fn new(
        arm: &Arm,
        theta_deg: [f64; 2],
        pressures_pa: [Option<f64>; 4],
        spool_m: [f64; 2],
    ) -> Result<Self> {
        let cfg = arm.config();
        for j in 0..2 {
            check_angle(j, theta_deg[j], cfg.joint_limits_deg[j])?;
            let lim = cfg.actuators[j].valve.spool_limit_m;
            if !(spool_m[j].is_finite() && spool_m[j].abs() <= lim) {
                return Err(PlantError::OutOfRange {
                    name: format!("u{}", j + 1),
                    value: spool_m[j],
                    valid: format!("[-{lim}, {lim}] m"),
                });
            }
        }
        let th = [theta_deg[0].to_radians(), theta_deg[1].to_radians()];
        let eq = arm.equilibrium_pressures(th);
        let mut p = [0.0; 4];
        for i in 0..2 {
            let c = &cfg.actuators[i].cylinder;
            let (gi, go) = (pressures_pa[2 * i], pressures_pa[2 * i + 1]);
            let (pi, po) = match (gi, go) {
                (Some(a), Some(b)) => (a, b),
                _ => {
                    let e = eq.clone()?;
                    let force = e[2 * i] * c.area_i_m2 - e[2 * i + 1] * c.area_o_m2;
                    match (gi, go) {
                        (Some(a), None) => (a, (a * c.area_i_m2 - force) / c.area_o_m2),
                        (None, Some(b)) => ((force + b * c.area_o_m2) / c.area_i_m2, b),
                        _ => (e[2 * i], e[2 * i + 1]),
                    }
                }
            };
            p[2 * i] = pi;
            p[2 * i + 1] = po;
        }
        for (k, v) in p.iter().enumerate() {
            if !(v.is_finite() && *v >= cfg.return_pa && *v <= cfg.supply_pa) {
                return Err(PlantError::OutOfRange {
                    name: ARM_STATE_NAMES[4 + k].into(),
                    value: *v,
                    valid: format!(
                        "[{}, {}] Pa (return to supply)",
                        cfg.return_pa, cfg.supply_pa
                    ),
                });
            }
        }
        Ok(ArmOperatingPoint {
            theta_rad: th,
            pressures_pa: p,
            spool_m,
        })
    }
}

/// An output of the arm's linear models. Angles in rad, velocities rad/s, positions m,
/// forces N (the thesis' units; the log contract uses degrees).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ArmOutput {
    /// Joint angle `theta_j` (0-based joint).
    Theta(usize),
    /// Joint velocity `omega_j`.
    Omega(usize),
    /// Tip x.
    X,
    /// Tip y.
    Y,
    /// Contact force along x.
    Fx,
    /// Contact force along y.
    Fy,
}

/// Valid output names of the arm's linear models.
pub const ARM_OUTPUT_NAMES: &str = "theta1, theta2, omega1, omega2, x, y, fx, fy";

impl ArmOutput {
    /// Parses a signal name.
    pub fn parse(name: &str) -> Result<Self> {
        Ok(match name {
            "theta1" => ArmOutput::Theta(0),
            "theta2" => ArmOutput::Theta(1),
            "omega1" => ArmOutput::Omega(0),
            "omega2" => ArmOutput::Omega(1),
            "x" => ArmOutput::X,
            "y" => ArmOutput::Y,
            "fx" => ArmOutput::Fx,
            "fy" => ArmOutput::Fy,
            _ => {
                return Err(PlantError::UnknownName {
                    kind: "signal",
                    name: name.into(),
                    valid: ARM_OUTPUT_NAMES.into(),
                })
            }
        })
    }
}

/// Parses an arm input name (`u1`, `u2`) to a 0-based joint.
pub fn parse_arm_input(name: &str) -> Result<usize> {
    match name {
        "u1" => Ok(0),
        "u2" => Ok(1),
        _ => Err(PlantError::UnknownName {
            kind: "input",
            name: name.into(),
            valid: "u1, u2".into(),
        }),
    }
}

/// The linear coefficients of the arm at an operating point (Table 4-2 style).
#[derive(Debug, Clone, PartialEq)]
pub struct ArmCoefficients {
    /// `H_ij` of (2-3), kg m^2.
    pub h: [[f64; 2]; 2],
    /// `J_i` of (2-6), m/rad.
    pub j: [f64; 2],
    /// `P` of (2-26), m/rad.
    pub p: [[f64; 2]; 2],
    /// `K_ui` of (2-10c), m^3/s per metre of spool.
    pub ku: [f64; 2],
    /// `K_pi` of (2-10c), m^5/(N s).
    pub kp: [f64; 2],
    /// `C_i`, m^5/N.
    pub c: [f64; 2],
    /// `d_i`, N s/m.
    pub d: [f64; 2],
    /// `A_Ii + A_Oi`, m^2.
    pub area_sum: [f64; 2],
    /// `A_Ii^2 + A_Oi^2`, m^4.
    pub area_sq: [f64; 2],
    /// Environments along x and y.
    pub env: [ContactAxis; 2],
}

/// Computes the linear coefficients at an operating point.
pub fn arm_coefficients(arm: &Arm, op: &ArmOperatingPoint) -> ArmCoefficients {
    let cfg = arm.config();
    let th = op.theta_rad;
    let h = arm.coefficients().inertia(th[1].cos());
    let j = arm.cylinder_jacobians(th);
    let p = arm.jacobian(th);
    let mut out = ArmCoefficients {
        h,
        j,
        p,
        ku: [0.0; 2],
        kp: [0.0; 2],
        c: [0.0; 2],
        d: [0.0; 2],
        area_sum: [0.0; 2],
        area_sq: [0.0; 2],
        env: [cfg.contact_x, cfg.contact_y],
    };
    for i in 0..2 {
        let a = &cfg.actuators[i];
        let pl = op.pressures_pa[2 * i] - op.pressures_pa[2 * i + 1];
        out.ku[i] = a.valve.ku(pl, cfg.supply_pa, cfg.return_pa);
        out.kp[i] = a.valve.kp(op.spool_m[i], pl, cfg.supply_pa, cfg.return_pa);
        out.c[i] = a.cylinder.compliance_m5_per_n;
        out.d[i] = a.cylinder.damping_n_s_per_m;
        out.area_sum[i] = a.cylinder.area_i_m2 + a.cylinder.area_o_m2;
        out.area_sq[i] = a.cylinder.area_sq_sum();
    }
    out
}

fn env_poly(e: &ContactAxis) -> Poly {
    if e.enabled {
        vec![e.m_kg, e.d_n_s_per_m, e.k_n_per_m]
    } else {
        vec![0.0]
    }
}

/// Closed-form SISO transfer function from `u_j` to `output` with the other joint locked:
/// `Theta_j/U_j = K_u (A_I + A_O) J / [(K_p + C s)(H_jj s^2 + J^2 d s + sum_a P_aj^2 e_a(s))
/// + J^2 (A_I^2 + A_O^2) s]`, which is (2-16) without environment and the denominator of
/// (2-33) with one; (2-17) multiplies by `s`, (2-33) by `P_aj e_a(s)`, positions by `P_aj`.
pub fn arm_siso_closed(
    arm: &Arm,
    op: &ArmOperatingPoint,
    input: usize,
    output: ArmOutput,
) -> Result<Tf> {
    let k = arm_coefficients(arm, op);
    let jn = input;
    let phi = vec![k.c[jn], k.kp[jn]];
    let jj = k.j[jn];
    let mut mech = vec![k.h[jn][jn], jj * jj * k.d[jn], 0.0];
    for a in 0..2 {
        mech = crate::poly::add(&mech, &scale(&env_poly(&k.env[a]), k.p[a][jn] * k.p[a][jn]));
    }
    let den = crate::poly::add(&mul(&phi, &mech), &[jj * jj * k.area_sq[jn], 0.0]);
    let gain = k.ku[jn] * k.area_sum[jn] * jj;
    let num: Poly = match output {
        ArmOutput::Theta(o) if o == jn => vec![gain],
        ArmOutput::Omega(o) if o == jn => vec![gain, 0.0],
        ArmOutput::X => vec![gain * k.p[0][jn]],
        ArmOutput::Y => vec![gain * k.p[1][jn]],
        ArmOutput::Fx => scale(&env_poly(&k.env[0]), gain * k.p[0][jn]),
        ArmOutput::Fy => scale(&env_poly(&k.env[1]), gain * k.p[1][jn]),
        _ => {
            return Err(PlantError::OutOfRange {
                name: "output".into(),
                value: f64::NAN,
                valid: format!(
                    "with input u{} and the other joint locked: theta{0}, omega{0}, x, y, fx, fy",
                    jn + 1
                ),
            })
        }
    };
    Ok(Tf::new(num, den))
}

/// Which MIMO closed form.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MimoForm {
    /// `[theta1, theta2]`, (2-15).
    Angles,
    /// `[x, y]`, (2-43).
    Position,
    /// `[fx, fy]`, (2-46).
    Force,
    /// `[fx, y]`, (2-51).
    Hybrid,
}

impl MimoForm {
    /// The form for an output pair, or an error listing the valid pairs.
    pub fn from_outputs(o: [ArmOutput; 2]) -> Result<Self> {
        use ArmOutput::*;
        match o {
            [Theta(0), Theta(1)] => Ok(MimoForm::Angles),
            [X, Y] => Ok(MimoForm::Position),
            [Fx, Fy] => Ok(MimoForm::Force),
            [Fx, Y] => Ok(MimoForm::Hybrid),
            _ => Err(PlantError::UnknownName {
                kind: "MIMO output pair",
                name: format!("{o:?}"),
                valid: "theta1,theta2 (2-15); x,y (2-43); fx,fy (2-46); fx,y (2-51)".into(),
            }),
        }
    }

    /// The outputs of the form.
    pub fn outputs(self) -> [ArmOutput; 2] {
        match self {
            MimoForm::Angles => [ArmOutput::Theta(0), ArmOutput::Theta(1)],
            MimoForm::Position => [ArmOutput::X, ArmOutput::Y],
            MimoForm::Force => [ArmOutput::Fx, ArmOutput::Fy],
            MimoForm::Hybrid => [ArmOutput::Fx, ArmOutput::Y],
        }
    }
}

fn pm_mul_const_right(m: &PolyMat2, c: &[[f64; 2]; 2]) -> PolyMat2 {
    let e =
        |r: usize, k: usize| crate::poly::add(&scale(&m[r][0], c[0][k]), &scale(&m[r][1], c[1][k]));
    [[e(0, 0), e(0, 1)], [e(1, 0), e(1, 1)]]
}

/// Closed-form MIMO transfer matrix `G[o][i]` from `[u1, u2]` (module doc). [`MimoForm::Force`]
/// needs environments on both axes, [`MimoForm::Hybrid`] on x only, the others none.
pub fn arm_mimo_closed(arm: &Arm, op: &ArmOperatingPoint, form: MimoForm) -> Result<[[Tf; 2]; 2]> {
    let k = arm_coefficients(arm, op);
    let need = match form {
        MimoForm::Angles | MimoForm::Position => [false, false],
        MimoForm::Force => [true, true],
        MimoForm::Hybrid => [true, false],
    };
    for (a, name) in ["x", "y"].iter().enumerate() {
        if k.env[a].enabled != need[a] {
            return Err(PlantError::OutOfRange {
                name: format!("contact_{name}"),
                value: f64::from(u8::from(k.env[a].enabled)),
                valid: format!(
                    "{} for the {form:?} form",
                    if need[a] {
                        "1 (environment along this axis)"
                    } else {
                        "0 (free motion along this axis)"
                    }
                ),
            });
        }
    }
    let phi = [vec![k.c[0], k.kp[0]], vec![k.c[1], k.kp[1]]];
    let hs = |r: usize, c: usize| -> Poly {
        let mut p = vec![k.h[r][c], 0.0, 0.0];
        if r == c {
            p[1] = k.j[r] * k.j[r] * k.d[r];
        }
        p
    };
    let mut m: PolyMat2 = Default::default();
    for r in 0..2 {
        for c in 0..2 {
            let mut e = mul(&phi[r], &hs(r, c));
            if r == c {
                e = crate::poly::add(&e, &[k.j[r] * k.j[r] * k.area_sq[r], 0.0]);
            }
            m[r][c] = e;
        }
    }
    let a = [
        k.ku[0] * k.area_sum[0] * k.j[0],
        k.ku[1] * k.area_sum[1] * k.j[1],
    ];
    let det_p = k.p[0][0] * k.p[1][1] - k.p[0][1] * k.p[1][0];
    let pinv = [
        [k.p[1][1] / det_p, -k.p[0][1] / det_p],
        [-k.p[1][0] / det_p, k.p[0][0] / det_p],
    ];
    let e = [env_poly(&k.env[0]), env_poly(&k.env[1])];
    // Build the polynomial matrix K whose inverse is taken, and the left factor L.
    let (kmat, left): (PolyMat2, PolyMat2) = match form {
        MimoForm::Angles => (m, [[vec![1.0], vec![0.0]], [vec![0.0], vec![1.0]]]),
        MimoForm::Position => (
            m,
            [
                [vec![k.p[0][0]], vec![k.p[0][1]]],
                [vec![k.p[1][0]], vec![k.p[1][1]]],
            ],
        ),
        MimoForm::Force | MimoForm::Hybrid => {
            let mut n = pm_mul_const_right(&m, &pinv);
            let ecols = if form == MimoForm::Force {
                [e[0].clone(), e[1].clone()]
            } else {
                [e[0].clone(), vec![0.0]]
            };
            for r in 0..2 {
                for c in 0..2 {
                    // (Phi J^T diag(e))_{rc} = Phi_r P_{cr} e_c
                    let extra = scale(&mul(&phi[r], &ecols[c]), k.p[c][r]);
                    n[r][c] = crate::poly::add(&n[r][c], &extra);
                }
            }
            let l1 = if form == MimoForm::Force {
                e[1].clone()
            } else {
                vec![1.0]
            };
            (n, [[e[0].clone(), vec![0.0]], [vec![0.0], l1]])
        }
    };
    let det = det2(&kmat);
    let adj = adj2(&kmat);
    let mut g: [[Tf; 2]; 2] = Default::default();
    for o in 0..2 {
        for i in 0..2 {
            // (L adj(K))_{oi} a_i
            let mut num = vec![0.0];
            for l in 0..2 {
                num = crate::poly::add(&num, &mul(&left[o][l], &adj[l][i]));
            }
            g[o][i] = Tf::new(scale(&num, a[i]), det.clone());
        }
    }
    Ok(g)
}

/// State scales of the arm models: rad, rad/s, MPa.
fn arm_scales(n_joints: usize) -> Vec<f64> {
    let mut s = Vec::new();
    for _ in 0..n_joints {
        s.extend_from_slice(&[1.0, 1.0, 1e6, 1e6]);
    }
    s
}

/// The thesis-reduced arm vector field and outputs (module doc), for the moving joints
/// `joints`; state `[theta, omega, p_i, p_o]` per moving joint (absolute values), inputs
/// the spools of the moving joints.
struct ReducedArm {
    k: ArmCoefficients,
    joints: Vec<usize>,
    theta0: [f64; 2],
    arm: Arm,
}

impl ReducedArm {
    fn tip(&self, x: &[f64]) -> ([f64; 2], [f64; 2]) {
        let mut d = [0.0; 2];
        let mut v = [0.0; 2];
        for (n, &j) in self.joints.iter().enumerate() {
            for a in 0..2 {
                d[a] += self.k.p[a][j] * (x[4 * n] - self.theta0[j]);
                v[a] += self.k.p[a][j] * x[4 * n + 1];
            }
        }
        (d, v)
    }

    /// Returns (state derivative, joint accelerations).
    fn field(&self, x: &[f64], u: &[f64]) -> Vec<f64> {
        let cfg = self.arm.config();
        let nj = self.joints.len();
        let (d, v) = self.tip(x);
        let mut rhs = vec![0.0; nj];
        let mut out = vec![0.0; 4 * nj];
        let mut mm = vec![vec![0.0; nj]; nj];
        for (r, &jr) in self.joints.iter().enumerate() {
            for (c, &jc) in self.joints.iter().enumerate() {
                mm[r][c] = self.k.h[jr][jc];
            }
        }
        for (n, &j) in self.joints.iter().enumerate() {
            let a = &cfg.actuators[j];
            let jj = self.k.j[j];
            let xdot = jj * x[4 * n + 1];
            let (pi, po) = (x[4 * n + 2], x[4 * n + 3]);
            let (qi, qo) =
                a.valve
                    .flows(u[n], pi, po, cfg.supply_pa, cfg.return_pa, Branch::Positive);
            let (dpi, dpo) = a.cylinder.pressure_rates(qi, qo, xdot);
            out[4 * n] = x[4 * n + 1];
            out[4 * n + 2] = dpi;
            out[4 * n + 3] = dpo;
            rhs[n] =
                jj * (a.cylinder.actuating_force(pi, po) - a.cylinder.damping_n_s_per_m * xdot);
        }
        for a in 0..2 {
            let e = &self.k.env[a];
            if !e.enabled {
                continue;
            }
            let f = e.k_n_per_m * d[a] + e.d_n_s_per_m * v[a];
            for (r, &jr) in self.joints.iter().enumerate() {
                rhs[r] -= self.k.p[a][jr] * f;
                for (c, &jc) in self.joints.iter().enumerate() {
                    mm[r][c] += e.m_kg * self.k.p[a][jr] * self.k.p[a][jc];
                }
            }
        }
        let acc = if nj == 1 {
            vec![rhs[0] / mm[0][0]]
        } else {
            let det = mm[0][0] * mm[1][1] - mm[0][1] * mm[1][0];
            vec![
                (mm[1][1] * rhs[0] - mm[0][1] * rhs[1]) / det,
                (mm[0][0] * rhs[1] - mm[1][0] * rhs[0]) / det,
            ]
        };
        for n in 0..nj {
            out[4 * n + 1] = acc[n];
        }
        out
    }

    fn output(&self, x: &[f64], u: &[f64], o: ArmOutput) -> f64 {
        let idx = |j: usize| self.joints.iter().position(|&q| q == j);
        let (d, v) = self.tip(x);
        match o {
            ArmOutput::Theta(j) => idx(j).map(|n| x[4 * n]).unwrap_or(self.theta0[j]),
            ArmOutput::Omega(j) => idx(j).map(|n| x[4 * n + 1]).unwrap_or(0.0),
            ArmOutput::X => d[0],
            ArmOutput::Y => d[1],
            ArmOutput::Fx | ArmOutput::Fy => {
                let a = if o == ArmOutput::Fx { 0 } else { 1 };
                let e = &self.k.env[a];
                if !e.enabled {
                    return 0.0;
                }
                let f = self.field(x, u);
                let mut acc = 0.0;
                for (n, &j) in self.joints.iter().enumerate() {
                    acc += self.k.p[a][j] * f[4 * n + 1];
                }
                e.k_n_per_m * d[a] + e.d_n_s_per_m * v[a] + e.m_kg * acc
            }
        }
    }
}

/// The full simulator model linearized at `op` (all 8 states), inputs `[u1, u2]`, the
/// requested outputs; contact forces from the simulator's contact model.
fn arm_full_ss(arm: &Arm, op: &ArmOperatingPoint, outputs: &[ArmOutput]) -> StateSpace {
    let x0 = [
        op.theta_rad[0],
        op.theta_rad[1],
        0.0,
        0.0,
        op.pressures_pa[0],
        op.pressures_pa[1],
        op.pressures_pa[2],
        op.pressures_pa[3],
    ];
    let f = |x: &[f64], u: &[f64]| -> Vec<f64> {
        let mut s = [0.0; 8];
        s.copy_from_slice(x);
        arm.derivative(&s, &[u[0], u[1]]).to_vec()
    };
    let g = |x: &[f64], u: &[f64]| -> Vec<f64> {
        let mut s = [0.0; 8];
        s.copy_from_slice(x);
        let (_, forces) = arm.derivative_and_forces(&s, &[u[0], u[1]]);
        let pos = arm.forward_kinematics([s[0], s[1]]);
        outputs
            .iter()
            .map(|o| match *o {
                ArmOutput::Theta(j) => s[j],
                ArmOutput::Omega(j) => s[2 + j],
                ArmOutput::X => pos[0],
                ArmOutput::Y => pos[1],
                ArmOutput::Fx => forces[0],
                ArmOutput::Fy => forces[1],
            })
            .collect()
    };
    let sx = [1.0, 1.0, 1.0, 1.0, 1e6, 1e6, 1e6, 1e6];
    let lim = arm.config().actuators[0].valve.spool_limit_m;
    numeric_ss(&f, &g, &x0, &op.spool_m, &sx, &[lim, lim])
}

fn reduced_arm(
    arm: &Arm,
    op: &ArmOperatingPoint,
    joints: Vec<usize>,
) -> (ReducedArm, Vec<f64>, Vec<f64>) {
    let cfg = arm.config();
    let k = arm_coefficients(arm, op);
    let mut x0 = Vec::new();
    let mut u0 = Vec::new();
    for &j in &joints {
        let pl = op.pressures_pa[2 * j] - op.pressures_pa[2 * j + 1];
        let sum = cfg.supply_pa + cfg.return_pa;
        x0.extend_from_slice(&[op.theta_rad[j], 0.0, (sum + pl) / 2.0, (sum - pl) / 2.0]);
        u0.push(op.spool_m[j]);
    }
    (
        ReducedArm {
            k,
            joints,
            theta0: op.theta_rad,
            arm: arm.clone(),
        },
        x0,
        u0,
    )
}

/// Numerical SISO transfer function from `u_j` to `output` ([`Method::Numeric`] or
/// [`Method::NumericFull`]), and its minimal state-space model (scaled states).
pub fn arm_siso_numeric(
    arm: &Arm,
    op: &ArmOperatingPoint,
    input: usize,
    output: ArmOutput,
    method: Method,
) -> Result<(Tf, StateSpace)> {
    let lim = arm.config().actuators[input].valve.spool_limit_m;
    match method {
        Method::NumericFull => {
            let ss = arm_full_ss(arm, op, &[output]);
            Ok(siso_tf(&ss, 0, input))
        }
        _ => {
            if let ArmOutput::Theta(o) | ArmOutput::Omega(o) = output {
                if o != input {
                    return Err(PlantError::OutOfRange {
                        name: "output".into(),
                        value: f64::NAN,
                        valid: format!("with input u{} and the other joint locked: theta{0}, omega{0}, x, y, fx, fy", input + 1),
                    });
                }
            }
            let (red, x0, u0) = reduced_arm(arm, op, vec![input]);
            let f = |x: &[f64], u: &[f64]| red.field(x, u);
            let g = |x: &[f64], u: &[f64]| vec![red.output(x, u, output)];
            let ss = numeric_ss(&f, &g, &x0, &u0, &arm_scales(1), &[lim]);
            Ok(siso_tf(&ss, 0, 0))
        }
    }
}

/// Numerical MIMO transfer matrix `G[o][i]` from `[u1, u2]` to `outputs`, each entry made
/// minimal separately.
pub fn arm_mimo_numeric(
    arm: &Arm,
    op: &ArmOperatingPoint,
    outputs: [ArmOutput; 2],
    method: Method,
) -> Result<[[Tf; 2]; 2]> {
    let ss = match method {
        Method::NumericFull => arm_full_ss(arm, op, &outputs),
        _ => {
            let lim = arm.config().actuators[0].valve.spool_limit_m;
            let (red, x0, u0) = reduced_arm(arm, op, vec![0, 1]);
            let f = |x: &[f64], u: &[f64]| red.field(x, u);
            let g = |x: &[f64], u: &[f64]| outputs.iter().map(|o| red.output(x, u, *o)).collect();
            numeric_ss(&f, &g, &x0, &u0, &arm_scales(2), &[lim, lim])
        }
    };
    let mut out: [[Tf; 2]; 2] = Default::default();
    for o in 0..2 {
        for i in 0..2 {
            out[o][i] = siso_tf(&ss, o, i).0;
        }
    }
    Ok(out)
}

// ---------------------------------------------------------------------------------------
// Rig
// ---------------------------------------------------------------------------------------

/// An output of the rig's linear models.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RigOutput {
    /// Piston position, (6-6) free or (6-19) on the spring.
    X,
    /// Piston velocity, (6-7).
    V,
    /// Spring force, (6-20).
    F,
}

impl RigOutput {
    /// Parses `x`, `v` or `f`.
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "x" => Ok(RigOutput::X),
            "v" => Ok(RigOutput::V),
            "f" => Ok(RigOutput::F),
            _ => Err(PlantError::UnknownName {
                kind: "signal",
                name: name.into(),
                valid: "x, v, f".into(),
            }),
        }
    }
}

/// An operating point of the rig.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigOperatingPoint {
    /// Piston position, m.
    pub x_m: f64,
    /// `[p_i, p_o]`, Pa.
    pub pressures_pa: [f64; 2],
    /// Spool, m.
    pub spool_m: f64,
}

impl RigOperatingPoint {
    /// At `x_m` with given or equilibrium pressures and the spool centred.
    pub fn new(rig: &Rig, x_m: f64, pressures_pa: Option<[f64; 2]>) -> Result<Self> {
        let [lo, hi] = rig.config().stroke_m;
        if !(x_m.is_finite() && x_m >= lo && x_m <= hi) {
            return Err(PlantError::OutOfRange {
                name: "x".into(),
                value: x_m,
                valid: format!("[{lo}, {hi}] m (the stroke)"),
            });
        }
        let p = match pressures_pa {
            Some(p) => p,
            None => rig.equilibrium_pressures(x_m)?,
        };
        Ok(RigOperatingPoint {
            x_m,
            pressures_pa: p,
            spool_m: 0.0,
        })
    }
}

/// Closed forms (6-6), (6-7) (free) and (6-19)/(6-20) (on the spring), input in the rig's
/// command unit (volts: `K_u` includes the valve gain beyond the dead-band); `m` is the
/// moving mass (piston, rod and cable load).
pub fn rig_closed(rig: &Rig, op: &RigOperatingPoint, output: RigOutput) -> Tf {
    let c = rig.config();
    let pl = op.pressures_pa[0] - op.pressures_pa[1];
    let ku = c.valve.ku(pl, c.supply_pa, c.return_pa) * c.command.gain();
    let kp = c.valve.kp(op.spool_m, pl, c.supply_pa, c.return_pa);
    let cy = &c.cylinder;
    let m = c.moving_mass_kg();
    let phi = vec![cy.compliance_m5_per_n, kp];
    let e = if c.spring.enabled {
        vec![c.spring.m_kg, c.spring.d_n_s_per_m, c.spring.k_n_per_m]
    } else {
        vec![0.0]
    };
    // [(m + m_e) s^2 + (d + d_e) s + k_e] (C s + K_p) + (A_I^2 + A_O^2) s
    let mech = crate::poly::add(&[m, cy.damping_n_s_per_m, 0.0], &e);
    let den = crate::poly::add(&mul(&mech, &phi), &[cy.area_sq_sum(), 0.0]);
    let g = ku * (cy.area_i_m2 + cy.area_o_m2);
    let num = match output {
        RigOutput::X => vec![g],
        RigOutput::V => vec![g, 0.0],
        RigOutput::F => scale(&e, g),
    };
    Tf::new(num, den)
}

/// Numerical rig transfer function: [`Method::Numeric`] with the thesis reduction
/// (positive valve branch at symmetric pressures, no Coulomb friction, bilateral spring,
/// load weight constant), [`Method::NumericFull`] from the simulator's vector field.
pub fn rig_numeric(
    rig: &Rig,
    op: &RigOperatingPoint,
    output: RigOutput,
    method: Method,
) -> Result<(Tf, StateSpace)> {
    let c = rig.config().clone();
    let gain = c.command.gain();
    let pl = op.pressures_pa[0] - op.pressures_pa[1];
    let sum = c.supply_pa + c.return_pa;
    let full = method == Method::NumericFull;
    let x0 = if full {
        vec![op.x_m, 0.0, op.pressures_pa[0], op.pressures_pa[1]]
    } else {
        vec![op.x_m, 0.0, (sum + pl) / 2.0, (sum - pl) / 2.0]
    };
    let u0 = [op.spool_m / gain];
    let x_ref = op.x_m;
    let reduced = move |x: &[f64], u: &[f64]| -> (Vec<f64>, f64) {
        let (qi, qo) = c.valve.flows(
            u[0] * gain,
            x[2],
            x[3],
            c.supply_pa,
            c.return_pa,
            Branch::Positive,
        );
        let (dpi, dpo) = c.cylinder.pressure_rates(qi, qo, x[1]);
        let s = &c.spring;
        let (fs, me) = if s.enabled {
            (s.k_n_per_m * (x[0] - x_ref) + s.d_n_s_per_m * x[1], s.m_kg)
        } else {
            (0.0, 0.0)
        };
        let fa = c.cylinder.actuating_force(x[2], x[3]) - c.cylinder.damping_n_s_per_m * x[1] - fs;
        let acc = fa / (c.moving_mass_kg() + me);
        (vec![x[1], acc, dpi, dpo], fs + me * acc)
    };
    let rig2 = rig.clone();
    let full_f = move |x: &[f64], u: &[f64]| -> (Vec<f64>, f64) {
        let mut s = [0.0; 4];
        s.copy_from_slice(x);
        // Linearize about the local gain beyond the dead-band: spool = gain * u.
        let (d, f) = rig2.derivative_and_force(&s, u[0] * gain);
        (d.to_vec(), f)
    };
    let fx = |x: &[f64], u: &[f64]| {
        if full {
            full_f(x, u).0
        } else {
            reduced(x, u).0
        }
    };
    let gx = |x: &[f64], u: &[f64]| {
        vec![match output {
            RigOutput::X => x[0],
            RigOutput::V => x[1],
            RigOutput::F => {
                if full {
                    full_f(x, u).1
                } else {
                    reduced(x, u).1
                }
            }
        }]
    };
    let ss = numeric_ss(&fx, &gx, &x0, &u0, &[1e-2, 1e-2, 1e6, 1e6], &[1.0]);
    Ok(siso_tf(&ss, 0, 0))
}
