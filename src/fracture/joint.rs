//! 4-node joint element: combined single and smeared crack model (docs/theory.md §4), written from
//! the formulas (no code taken from any other implementation).
//!
//! # Geometry and sign conventions (docs/theory.md §4.1)
//! Face A is `i0 → i1`; face B holds the paired nodes `i3` (paired with `i0`) and `i2` (paired
//! with `i1`). Tangent `e = ½[(x1 − x0) + (x2 − x3)]`, length `h = |e|`, unit tangent `ê = e/h`,
//! normal `n̂ = ê` rotated by +90°. At each end the relative displacement `Δ = x_B − x_A` of the
//! node pair gives the opening `o = Δ·n̂` and the slip `s = Δ·ê`; the middle point takes the mean
//! of the two ends.
//!
//! **Orientation:** `o > 0` means face B has moved to the `+n̂` side of face A. The element must
//! therefore be built with the body carrying face A on the `−n̂` side, i.e. to the *right* of
//! `i0 → i1` (`i0 → i1` runs clockwise around A's triangle) and the body carrying face B on the
//! `+n̂` side. With the opposite ordering an interpenetration would be read as an opening.
//!
//! # Constitutive law per integration point (docs/theory.md §4.2–4.4)
//! With `δ_p = 2 h f_t / p` (opening at peak; initial slope `2 f_t/δ_p = p/h`):
//! * compression `o < 0`: `σ = (p/h)·o`, never damaged;
//! * pre-peak `0 ≤ o ≤ δ_p`: `σ = z(D) f_t [2(o/δ_p) − (o/δ_p)²]`;
//! * post-peak `o > δ_p`: `σ = z(D) f_t`.
//!
//! Shear strength (Mohr–Coulomb, σ < 0 in compression): `f_s = c` for `σ ≥ 0`,
//! `f_s = c − μ_i σ` for `σ < 0`; `s_p = 2 h f_s / p`; pre-peak
//! `τ = z(D) f_s [2(|s|/s_p) − (|s|/s_p)²] sign(s)`, post-peak `τ = z(D) f_s sign(s)`.
//!
//! The pre-peak branches are multiplied by `z(D)` (as in Y2D, docs/theory.md §4.2): with that, the law
//! is continuous in `o` for a damaged point (a damaged point that recloses below `δ_p` does not
//! regain its full strength), shear damage also lowers the normal strength, and the energy
//! bookkeeping below is exact. Before any damage (`D = 0`, `z = 1`) the branches are exactly
//! the ones of the brief.
//!
//! Mixed-mode damage: `D = √[((o − δ_p)₊/δ_c)² + ((|s| − s_p)₊/s_c)²]`, kept as the history
//! maximum per point and clipped to 1. A point with `D ≥ 1` has failed; the joint **breaks**
//! when 2 of its 3 points have failed, and from then on (including the breaking call) it gives
//! no force at all.
//!
//! # Softening lengths: exact fracture energies
//! The energy per unit joint area of a monotone pure mode-I test is
//! `∫σ do = (2/3) f_t δ_p + f_t δ_c ∫₀¹ z(D) dD`, with `∫₀¹ z = Z₁ =` [`Z_INTEGRAL`]
//! `≈ 0.386307` (computed in closed form, see [`softening_integral`]). We choose
//! `δ_c = (G_I − (2/3) f_t δ_p) / (Z₁ f_t)` so that this energy is exactly `G_I`, and likewise
//! `s_c = (G_II − (2/3) f_s s_p) / (Z₁ f_s)` so that pure mode II (at the current normal stress,
//! which sets `f_s`) dissipates exactly `G_II`. Guard: if `G` is too small for that (the
//! pre-peak area alone already exceeds `G`, or `δ_c` would be shorter than the pre-peak
//! opening), we use `δ_c = δ_p` (`s_c = s_p`); the dissipated energy is then larger than `G`
//! (`(2/3 + Z₁) f_t δ_p`) — refine the mesh or lower `p`'s effect (`δ_p ∝ h/p`) if that matters.
//! Note `δ_p` and so `δ_c` depend on the joint length `h` (the pre-peak area is subtracted).
//!
//! # Dissipated energy (bookkeeping)
//! Per point, the energy no longer recoverable after damage `D` on a proportional post-peak path
//! is `Φ(D) = E_pre (1 − z(D)) + E_soft [Z(D) − D z(D)]`, where `Z(D) = ∫₀ᴰ z`,
//! `E_pre` is the elastic energy of the (undamaged) pre-peak branches at the current point
//! (`(2/3) f_t δ_p` once past the normal peak, likewise in shear), and
//! `E_soft = f_t δ_c cos θ + f_s s_c sin θ`, `θ` the direction of the post-peak vector
//! `((o − δ_p)₊/δ_c, (|s| − s_p)₊/s_c)`. (`Φ` = work done − energy recoverable by unloading at
//! fixed `D`.) Each call returns `Σ w_k [Φ_k(D_new) − Φ_k(D_old)]` with the Simpson weights
//! `w = (h/6, h/6, 2h/3)` (J/m). In pure mode I (II) the total is exactly `h G_I` (`h G_II`).
//! When the joint breaks, the elastic energy still stored in it (unfailed points, and any
//! compression) leaves the system with the force and is added to `dissipated` as well, so
//! that work input = kinetic + stored + dissipated.
//!
//! # Nodal forces
//! Traction on face A at point `k`: `t_k = σ_k n̂ + τ_k ê` (σ > 0 in tension pulls A towards B).
//! Consistent Simpson distribution: pair `(i0, i3)` gets `F₀ = (h/6) t₀ + (h/3) t_m`, pair
//! `(i1, i2)` gets `F₁ = (h/6) t₁ + (h/3) t_m`; `+F` on the face-A node, `−F` on the face-B
//! node, so the forces sum to zero.

use crate::geom::{dot, norm, sub, Vec2};

/// Joint material (validated by the caller): tensile strength `f_t` (Pa), cohesion `c` (Pa),
/// internal friction coefficient `mu_i = tan(φ_i)`, fracture energies `G_I`, `G_II` (J/m²),
/// joint penalty `p` (Pa).
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
pub struct JointLaw {
    /// Tensile strength f_t (Pa).
    pub ft: f64,
    /// Cohesion c (Pa).
    pub cohesion: f64,
    /// Internal friction coefficient μ_i = tan φ_i (–).
    pub mu_i: f64,
    /// Mode I fracture energy G_I (J/m²).
    pub gi: f64,
    /// Mode II fracture energy G_II (J/m²).
    pub gii: f64,
    /// Joint penalty p (Pa): the initial stiffness is p/h per unit area (`docs/theory.md §4.2`).
    pub penalty: f64,
}

/// State of one joint: damage per integration point (`[end 0, end 1, middle]`, each the history
/// maximum of D), broken flag, failure mode (set when it breaks).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct JointState {
    /// Damage D in [0, 1] at the two ends and the middle (history maxima).
    pub damage: [f64; 3],
    /// The joint has failed: it carries no force, and its faces are contact surface.
    pub broken: bool,
    /// How it failed (`None` while intact).
    pub mode: Option<FailureMode>,
}

/// Failure mode of a broken joint, classified from the kinematics of the point(s) whose failure
/// broke it: `I` if `|s| ≤ s_p`, else `II` if `o ≤ δ_p`, else `Mixed`. When several points fail
/// in the same call with different classifications, the joint's mode is `Mixed`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum FailureMode {
    /// Opening (mode I).
    I,
    /// Sliding (mode II).
    II,
    /// Both.
    Mixed,
}

/// What one call of [`joint_forces`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointOutcome {
    /// Energy dissipated in this call (J per metre of thickness), see the module docs.
    pub dissipated: f64,
    /// The joint broke in this call.
    pub newly_broken: bool,
    /// Largest damage of the three points after the call.
    pub max_damage: f64,
}

/// Softening-curve constants (docs/theory.md §4.2, Book p.257).
const A: f64 = 0.63;
const B: f64 = 1.8;
const C: f64 = 6.0;
/// `(a + b − 1)/(a + b)`.
const ZA: f64 = (A + B - 1.0) / (A + B);
/// Exponent factor `(a + c b)/((a + b)(1 − a − b))`.
const ZB: f64 = (A + C * B) / ((A + B) * (1.0 - A - B));

/// `∫₀¹ z(D) dD`, from the closed form [`softening_integral`]`(1)` (theory.md quotes 0.3863;
/// the tests check this value against the closed form and a fine numerical quadrature).
pub const Z_INTEGRAL: f64 = 0.386_307_294_743_942_7;

/// Softening curve `z(D) = [1 − ((a+b−1)/(a+b)) exp(D (a+cb)/((a+b)(1−a−b)))] [a(1−D) + b(1−D)^c]`
/// with a = 0.63, b = 1.8, c = 6; `z(0) = 1`, `z(1) = 0`, decreasing. `D` is clamped to [0, 1].
/// The kernel evaluates it through `z_with_exp`; this form is the tests' reference.
#[cfg(test)]
pub fn softening_z(d: f64) -> f64 {
    if d <= 0.0 {
        return 1.0;
    }
    let d = d.min(1.0);
    z_with_exp(d, (ZB * d).exp())
}

#[inline]
fn z_with_exp(d: f64, ex: f64) -> f64 {
    let u = 1.0 - d;
    let u2 = u * u;
    let u6 = u2 * u2 * u2;
    (1.0 - ZA * ex) * (A * u + B * u6)
}

/// `Z(D) = ∫₀ᴰ z(x) dx` in closed form (c = 6 is an integer): with `u = 1 − x` and
/// `P = a u + b u⁶`, `∫P = −a u²/2 − b u⁷/7` and `∫P e^{βx} = e^{βx} Σₖ (dᵏP/duᵏ)/β^{k+1}`.
/// `D` is clamped to [0, 1]. The kernel uses `integral_with_exp`; this form is the tests'.
#[cfg(test)]
pub fn softening_integral(d: f64) -> f64 {
    if d <= 0.0 {
        return 0.0;
    }
    let d = d.min(1.0);
    integral_with_exp(d, (ZB * d).exp())
}

#[inline]
fn integral_with_exp(d: f64, ex: f64) -> f64 {
    poly_part(1.0 - d) - poly_part(1.0) - ZA * (ex * exp_poly(1.0 - d) - exp_poly(1.0))
}

/// `−a u²/2 − b u⁷/7`.
#[inline]
fn poly_part(u: f64) -> f64 {
    let u2 = u * u;
    let u7 = u2 * u2 * u2 * u;
    -A * u2 / 2.0 - B * u7 / 7.0
}

/// `Σₖ (dᵏP/duᵏ)(u) / β^{k+1}`, k = 0..6, `P = a u + b u⁶`.
#[inline]
fn exp_poly(u: f64) -> f64 {
    let u2 = u * u;
    let u3 = u2 * u;
    let u4 = u2 * u2;
    let u5 = u4 * u;
    let u6 = u3 * u3;
    let terms = [
        A * u + B * u6,
        A + 6.0 * B * u5,
        30.0 * B * u4,
        120.0 * B * u3,
        360.0 * B * u2,
        720.0 * B * u,
        720.0 * B,
    ];
    let mut s = 0.0;
    let mut bp = ZB; // β^{k+1}
    for t in terms {
        s += t / bp;
        bp *= ZB;
    }
    s
}

/// `(z(D), Z(D) − D z(D))` with one `exp`: the softening curve and the softening part of the
/// dissipated energy per unit post-peak length.
#[inline]
fn softening_state(d: f64) -> (f64, f64) {
    if d <= 0.0 {
        return (1.0, 0.0);
    }
    let d = d.min(1.0);
    let ex = (ZB * d).exp();
    let z = z_with_exp(d, ex);
    (z, integral_with_exp(d, ex) - d * z)
}

/// Softening length `(G − (2/3) f l_p)/(Z₁ f)`, at least `l_p` (see the module docs).
#[inline]
fn softening_length(g: f64, f: f64, peak: f64) -> f64 {
    let l = (g - 2.0 / 3.0 * f * peak) / (Z_INTEGRAL * f);
    l.max(peak)
}

/// Energy per unit area under the undamaged pre-peak curve `f [2r − r²]` from 0 to `r = x/l_p`
/// (`r` clamped to [0, 1]): `f l_p (r² − r³/3)`.
#[inline]
fn prepeak_energy(f: f64, peak: f64, x: f64) -> f64 {
    if f <= 0.0 || peak <= 0.0 {
        return 0.0;
    }
    let r = (x / peak).clamp(0.0, 1.0);
    f * peak * r * r * (1.0 - r / 3.0)
}

/// Result of one integration point.
#[derive(Clone, Copy)]
struct Point {
    sigma: f64,
    tau: f64,
    damage: f64,
    dissipated: f64,
    /// Inputs of [`Point::stored`].
    o: f64,
    abs_s: f64,
    fs: f64,
    z: f64,
    mode: FailureMode,
}

/// Per-joint constants of the normal law (shared by the three points).
#[derive(Clone, Copy)]
struct Normal {
    /// Initial stiffness per unit area `p/h`.
    k: f64,
    /// `2h/p`: peak displacement per unit strength.
    l: f64,
    ft: f64,
    dp: f64,
    dc: f64,
}

impl Normal {
    #[inline]
    fn new(h: f64, law: &JointLaw) -> Self {
        let ft = law.ft.max(0.0);
        let l = 2.0 * h / law.penalty;
        let dp = l * ft;
        let dc = if ft > 0.0 {
            softening_length(law.gi, ft, dp)
        } else {
            0.0
        };
        Normal {
            k: law.penalty / h,
            l,
            ft,
            dp,
            dc,
        }
    }
}

impl Point {
    /// Elastic energy per unit area still stored in the damageable (tension/shear) branches,
    /// released if the joint breaks now. Compression energy is not counted: it is not
    /// damage-related, and after breaking the contact penalty takes over the closed faces.
    fn stored(&self, nl: &Normal) -> f64 {
        let sp = nl.l * self.fs;
        let e_pre = prepeak_energy(nl.ft, nl.dp, self.o) + prepeak_energy(self.fs, sp, self.abs_s);
        self.z * (e_pre + nl.ft * (self.o - nl.dp).max(0.0) + self.fs * (self.abs_s - sp).max(0.0))
    }
}

#[inline]
fn point(o: f64, s: f64, d_old: f64, nl: &Normal, law: &JointLaw) -> Point {
    let Normal { k, l, ft, dp, dc } = *nl;
    let compression = o < 0.0;
    let sigma_c = if compression { k * o } else { 0.0 };
    // Mohr–Coulomb shear strength; a point without shear strength carries no shear and is not
    // damaged by slip.
    let fs = (law.cohesion - law.mu_i * sigma_c).max(0.0);
    let sp = l * fs;
    let abs_s = s.abs();

    let dn = if ft > 0.0 && o > dp {
        (o - dp) / dc
    } else {
        0.0
    };
    let sc = if fs > 0.0 && abs_s > sp {
        softening_length(law.gii, fs, sp)
    } else {
        0.0
    };
    let ds = if sc > 0.0 { (abs_s - sp) / sc } else { 0.0 };
    let d_trial = (dn * dn + ds * ds).sqrt();
    let damage = if d_trial > d_old {
        d_trial.min(1.0)
    } else {
        d_old
    };
    let (z, psi) = softening_state(damage);

    let sigma = if compression {
        sigma_c
    } else if ft <= 0.0 {
        0.0
    } else if o <= dp {
        let r = o / dp;
        z * ft * r * (2.0 - r)
    } else {
        z * ft
    };
    let tau = if fs <= 0.0 {
        0.0
    } else if abs_s <= sp {
        let q = abs_s / sp;
        z * fs * q * (2.0 - q) * s.signum()
    } else {
        z * fs * s.signum()
    };

    let dissipated = if damage > d_old && d_trial > 0.0 {
        let e_pre = prepeak_energy(ft, dp, o) + prepeak_energy(fs, sp, abs_s);
        let e_soft = (ft * dc * dn + fs * sc * ds) / d_trial;
        let (z_old, psi_old) = softening_state(d_old);
        e_pre * (z_old - z) + e_soft * (psi - psi_old)
    } else {
        0.0
    };

    let mode = if abs_s <= sp {
        FailureMode::I
    } else if o <= dp {
        FailureMode::II
    } else {
        FailureMode::Mixed
    };
    Point {
        sigma,
        tau,
        damage,
        dissipated,
        o,
        abs_s,
        fs,
        z,
        mode,
    }
}

/// Forces of one 4-node joint (module docs: conventions, law, energy). `x = [x_i0, x_i1, x_i2,
/// x_i3]`; forces are ADDED to `f` in the same order. Updates `state` (damage history, broken
/// flag, mode). A broken joint, or a degenerate one (`h` zero or not finite), adds nothing.
pub fn joint_forces(
    x: &[Vec2; 4],
    law: &JointLaw,
    state: &mut JointState,
    f: &mut [Vec2; 4],
) -> JointOutcome {
    let max3 = |d: &[f64; 3]| d[0].max(d[1]).max(d[2]);
    if state.broken {
        return JointOutcome {
            max_damage: max3(&state.damage),
            ..JointOutcome::default()
        };
    }
    let a = sub(x[1], x[0]);
    let b = sub(x[2], x[3]);
    let e = [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])];
    let h = norm(e);
    if !(h > 0.0 && h.is_finite()) {
        return JointOutcome {
            max_damage: max3(&state.damage),
            ..JointOutcome::default()
        };
    }
    let t = [e[0] / h, e[1] / h];
    let n = [-t[1], t[0]];
    let d0 = sub(x[3], x[0]);
    let d1 = sub(x[2], x[1]);
    let (o0, s0) = (dot(d0, n), dot(d0, t));
    let (o1, s1) = (dot(d1, n), dot(d1, t));
    let (om, sm) = (0.5 * (o0 + o1), 0.5 * (s0 + s1));

    let nl = Normal::new(h, law);
    let pts = [
        point(o0, s0, state.damage[0], &nl, law),
        point(o1, s1, state.damage[1], &nl, law),
        point(om, sm, state.damage[2], &nl, law),
    ];
    let w = [h / 6.0, h / 6.0, 2.0 * h / 3.0];
    let mut dissipated = 0.0;
    let mut failed = 0;
    let mut mode: Option<FailureMode> = None;
    let mut mode_any: Option<FailureMode> = None;
    let merge = |m: Option<FailureMode>, new: FailureMode| match m {
        None => Some(new),
        Some(old) if old == new => Some(old),
        Some(_) => Some(FailureMode::Mixed),
    };
    for (k, pt) in pts.iter().enumerate() {
        dissipated += w[k] * pt.dissipated;
        if pt.damage >= 1.0 {
            failed += 1;
            mode_any = merge(mode_any, pt.mode);
            if state.damage[k] < 1.0 {
                mode = merge(mode, pt.mode);
            }
        }
        state.damage[k] = pt.damage;
    }
    let max_damage = max3(&state.damage);

    if failed >= 2 {
        state.broken = true;
        state.mode = mode.or(mode_any);
        for (k, pt) in pts.iter().enumerate() {
            dissipated += w[k] * pt.stored(&nl);
        }
        return JointOutcome {
            dissipated,
            newly_broken: true,
            max_damage,
        };
    }

    let tr = |pt: &Point| {
        [
            pt.sigma * n[0] + pt.tau * t[0],
            pt.sigma * n[1] + pt.tau * t[1],
        ]
    };
    let (t0, t1, tm) = (tr(&pts[0]), tr(&pts[1]), tr(&pts[2]));
    let (we, wm) = (h / 6.0, h / 3.0);
    for c in 0..2 {
        let f0 = we * t0[c] + wm * tm[c];
        let f1 = we * t1[c] + wm * tm[c];
        f[0][c] += f0;
        f[3][c] -= f0;
        f[1][c] += f1;
        f[2][c] -= f1;
    }
    JointOutcome {
        dissipated,
        newly_broken: false,
        max_damage,
    }
}

/// Elastic energy stored in an intact joint (J per m of thickness): the Simpson sum
/// `Σ w_k e_k`, `w = (h/6, h/6, 2h/3)`, of the energy recoverable by unloading each point at its
/// current damage (the same quantity the kernel books as dissipated when the joint breaks),
/// plus `½ (p/h) o²` for points in compression. The nodal forces of [`joint_forces`] are the
/// derivatives of this sum (for fixed `h` and damage), so energy.csv's balance closes with it.
/// A broken or degenerate joint stores nothing.
pub fn joint_energy(x: &[Vec2; 4], law: &JointLaw, state: &JointState) -> f64 {
    if state.broken {
        return 0.0;
    }
    let a = sub(x[1], x[0]);
    let b = sub(x[2], x[3]);
    let e = [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])];
    let h = norm(e);
    if !(h > 0.0 && h.is_finite()) {
        return 0.0;
    }
    let t = [e[0] / h, e[1] / h];
    let n = [-t[1], t[0]];
    let d0 = sub(x[3], x[0]);
    let d1 = sub(x[2], x[1]);
    let (o0, s0) = (dot(d0, n), dot(d0, t));
    let (o1, s1) = (dot(d1, n), dot(d1, t));
    let os = [(o0, s0), (o1, s1), (0.5 * (o0 + o1), 0.5 * (s0 + s1))];
    let w = [h / 6.0, h / 6.0, 2.0 * h / 3.0];
    let nl = Normal::new(h, law);
    let mut sum = 0.0;
    for k in 0..3 {
        let (o, s) = os[k];
        let pt = point(o, s, state.damage[k], &nl, law);
        let mut e = pt.stored(&nl);
        if o < 0.0 {
            e += 0.5 * nl.k * o * o;
        }
        sum += w[k] * e;
    }
    sum
}

/// Critical time step of one intact joint between nodes of lumped mass `node_mass` (kg per
/// metre of thickness): `Δt = 2 √(m / p)`.
///
/// Derivation: the initial stiffness per unit area is `p/h` in opening, compression and slip
/// alike (the pre-peak slopes `2f_t/δ_p` and `2f_s/s_p`; the tangent stiffness only decreases
/// after that). With the consistent Simpson distribution, relative end displacements `(u₀, u₁)`
/// give end forces `p [1/3 1/6; 1/6 1/3] (u₀, u₁)` — `h` cancels — so the 4-node stiffness is
/// that matrix ⊗ `[1 −1; −1 1]`, whose largest eigenvalue is `p` (uniform opening; equal to its
/// Gershgorin row sum). With equal masses `m`, `ω_max² = p/m` and the central-difference limit
/// `Δt ≤ 2/ω_max` gives `2√(m/p)`, independent of `h` (which is only checked to be positive).
///
/// This is the joint alone: a node shared by `n` joints sees up to `n` times the stiffness
/// (divide by `√n`), plus its elements and contacts; the caller takes the minimum over the
/// system and applies a safety factor. Returns `f64::INFINITY` for `h ≤ 0` or `p ≤ 0` (no
/// stiffness), `0.0` for a non-positive mass.
pub fn joint_critical_dt(h: f64, node_mass: f64, penalty: f64) -> f64 {
    if h.is_nan() || penalty.is_nan() || h <= 0.0 || penalty <= 0.0 {
        return f64::INFINITY;
    }
    if node_mass.is_nan() || node_mass <= 0.0 {
        return 0.0;
    }
    2.0 * (node_mass / penalty).sqrt()
}

#[cfg(test)]
mod tests;
