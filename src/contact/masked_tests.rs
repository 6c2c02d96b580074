//! Tests of the surface-aware (masked) potential kernel (masked.rs).

use super::masked::{clip_integrate_masked, normal_ordering_masked, pieces};
use super::potential::{EdgeHit, Tri};
use super::tests::{add_all, area2, fmax, moment, pairs, Mix, PN};
use super::*;
use crate::geom::{cross, Vec2};

const Z: [Vec2; 3] = [[0.0; 2]; 3];

fn law() -> ContactLaw {
    ContactLaw {
        pn: PN,
        pt: 0.5 * PN,
        mu: 0.6,
        model: TangentialModel::Fdem,
    }
}

/// A random mask with 1, 2 or 3 boundary edges.
fn random_mask(rng: &mut Mix) -> u8 {
    1 + (rng.next() * 7.0) as u8 % 7
}

/// Masked potential $3\min_{m\in S}\lambda_m$ at a point (no clipping).
fn phi(t: &Tri, mask: u8, p: Vec2) -> f64 {
    let l = t.bary(p);
    let s = pieces(mask);
    3.0 * (0..3)
        .filter(|&m| (s >> m) & 1 == 1)
        .map(|m| l[m])
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn masks_111_reproduce_plain_kernel() {
    let mut rng = Mix(31);
    let law = law();
    for (a, b) in pairs() {
        let va = [0, 1, 2].map(|_| [rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)]);
        let vb = [0, 1, 2].map(|_| [rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)]);
        let s0 = [0.0; 6].map(|_| rng.range(-1e-4, 1e-4));
        for mask in [0b111, 0] {
            let (mut fa, mut fb, mut s1) = (Z, Z, s0);
            let o1 = pair_forces(&a, &va, &b, &vb, &law, 1e-4, &mut s1, &mut fa, &mut fb);
            let (mut ga, mut gb, mut s2) = (Z, Z, s0);
            let o2 = pair_forces_masked(
                &a, mask, &va, &b, mask, &vb, &law, 1e-4, &mut s2, &mut ga, &mut gb,
            );
            let scale = fmax(&fa, &fb);
            for i in 0..3 {
                for c in 0..2 {
                    assert!((fa[i][c] - ga[i][c]).abs() <= 1e-12 * scale);
                    assert!((fb[i][c] - gb[i][c]).abs() <= 1e-12 * scale);
                }
            }
            for i in 0..6 {
                assert!((s1[i] - s2[i]).abs() <= 1e-12 * s1[i].abs().max(1e-12));
            }
            assert_eq!(o1.touching, o2.touching);
            assert!((o1.potential - o2.potential).abs() <= 1e-12 * o1.potential);
            assert!((o1.dissipated - o2.dissipated).abs() <= 1e-12 * o1.dissipated.max(1e-300));
            assert!(
                (o1.tangential_energy - o2.tangential_energy).abs() <= 1e-12 * o1.tangential_energy
            );
            assert_eq!(o1.depth, o2.depth);
            let (mut na, mut nb, mut ma, mut mb) = (Z, Z, Z, Z);
            assert!(normal_forces(&a, &b, PN, &mut na, &mut nb));
            assert!(normal_forces_masked(
                &a, mask, &b, mask, PN, &mut ma, &mut mb
            ));
            for i in 0..3 {
                for c in 0..2 {
                    assert!((na[i][c] - ma[i][c]).abs() <= 1e-12 * scale);
                    assert!((nb[i][c] - mb[i][c]).abs() <= 1e-12 * scale);
                }
            }
            let (e1, e2) = (
                pair_energy(&a, &b, PN),
                pair_energy_masked(&a, mask, &b, mask, PN),
            );
            assert!((e1 - e2).abs() <= 1e-12 * e1, "{e1} vs {e2}");
        }
    }
}

/// The random pairs with random masks, plus every mask combination on the named configurations
/// (vertex inside, hexagram edge crossings, nested).
fn masked_pairs() -> Vec<([Vec2; 3], u8, [Vec2; 3], u8)> {
    let mut rng = Mix(4242);
    let ps = pairs();
    let mut v: Vec<_> = ps
        .iter()
        .map(|&(a, b)| (a, random_mask(&mut rng), b, random_mask(&mut rng)))
        .collect();
    for &(a, b) in &ps[ps.len() - 3..] {
        for ma in 1..8 {
            for mb in 1..8 {
                v.push((a, ma, b, mb));
            }
        }
    }
    v
}

#[test]
fn masked_forces_are_minus_energy_gradient() {
    for (a, ma, b, mb) in masked_pairs() {
        let (mut fa, mut fb) = (Z, Z);
        normal_forces_masked(&a, ma, &b, mb, PN, &mut fa, &mut fb);
        let scale = fmax(&fa, &fb);
        assert!(scale > 0.0);
        let h = 1e-7;
        for tri in 0..2 {
            for i in 0..3 {
                for c in 0..2 {
                    let e = |d: f64| {
                        let (mut a2, mut b2) = (a, b);
                        if tri == 0 {
                            a2[i][c] += d;
                        } else {
                            b2[i][c] += d;
                        }
                        pair_energy_masked(&a2, ma, &b2, mb, PN)
                    };
                    let g = (e(h) - e(-h)) / (2.0 * h);
                    let f = if tri == 0 { fa[i][c] } else { fb[i][c] };
                    assert!(
                        (f + g).abs() < 1e-5 * scale,
                        "masks {ma:03b} {mb:03b} tri {tri} node {i} comp {c}: f = {f}, -dE/dx = {}",
                        -g
                    );
                }
            }
        }
    }
}

#[test]
fn masked_forces_and_moments_balance() {
    let mut rng = Mix(17);
    let law = law();
    for (a, ma, b, mb) in masked_pairs() {
        for friction in [false, true] {
            let (mut fa, mut fb) = (Z, Z);
            if friction {
                let va = [0, 1, 2].map(|_| [rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)]);
                let vb = [0, 1, 2].map(|_| [rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)]);
                let mut slip = [0.0; 6].map(|_| rng.range(-1e-3, 1e-3));
                let o = pair_forces_masked(
                    &a, ma, &va, &b, mb, &vb, &law, 1e-4, &mut slip, &mut fa, &mut fb,
                );
                assert!(o.touching);
                let e = pair_energy_masked(&a, ma, &b, mb, PN);
                assert!(
                    (o.potential - e).abs() < 1e-10 * e,
                    "{} vs {e}",
                    o.potential
                );
            } else {
                assert!(normal_forces_masked(&a, ma, &b, mb, PN, &mut fa, &mut fb));
            }
            let scale = fmax(&fa, &fb);
            let s = add_all(&fa, &fb);
            assert!(
                s[0].abs() < 1e-12 * scale && s[1].abs() < 1e-12 * scale,
                "{s:?}"
            );
            let m = moment(&a, &fa) + moment(&b, &fb);
            assert!(m.abs() < 1e-12 * scale * 3.0, "moment {m} vs {scale}");
        }
    }
}

#[test]
fn masked_parallel_edge_along_boundary_edge_is_exact() {
    // target of height h = 0.8 over its base (edge 0: nodes 0 → 1), contactor edge of length 0.4
    // at depth δ above it; every mask containing the base
    let t = [[0.0, 0.0], [1.0, 0.0], [0.5, 0.8]];
    let tt = Tri::new(&t);
    for mask in [0b001, 0b011, 0b101, 0b111] {
        for delta in [1e-4, 3e-3, 0.05] {
            let c = [[0.5, -0.5], [0.7, delta], [0.3, delta]];
            let lam = c.map(|p| tt.bary(p));
            let hit = clip_integrate_masked(&lam[1], &lam[2], pieces(mask));
            let (l, h) = (0.4, 0.8);
            let expect = 3.0 * delta * l / h;
            assert!(
                (l * hit.i0 - expect).abs() < 1e-12 * expect,
                "{mask:03b}: {}",
                l * hit.i0
            );
            assert!((hit.i1 - 0.5 * hit.i0).abs() < 1e-15);
            let tc = Tri::new(&c);
            let only = [EdgeHit::default(), hit, EdgeHit::default()];
            let (mut fc, mut ft) = (Z, Z);
            normal_ordering_masked(
                &tc,
                &tt,
                pieces(mask),
                &lam,
                &only,
                &[EdgeHit::default(); 3],
                PN,
                &mut fc,
                &mut ft,
            );
            let (sc, st) = (add_all(&fc, &Z), add_all(&ft, &Z));
            assert!(sc[0].abs() < 1e-12 * PN * expect);
            assert!((sc[1] + PN * expect).abs() < 1e-12 * PN * expect);
            assert!((st[1] - PN * expect).abs() < 1e-12 * PN * expect);
        }
    }
}

/// $p\int_\Omega(\nabla\varphi_a-\nabla\varphi_b)\,dA$ for masked potentials by rows: on each row
/// the piece intersections are exact x-intervals, rows by the midpoint rule.
/// The rows run at an odd angle, so that no edge is parallel to them (the row rule is only first
/// order there).
fn area_integral_on_a(a: &[Vec2; 3], ma: u8, b: &[Vec2; 3], mb: u8, rows: usize) -> Vec2 {
    let (c, s) = (0.4321f64.cos(), 0.4321f64.sin());
    let rot = |p: Vec2| [c * p[0] - s * p[1], s * p[0] + c * p[1]];
    let f = area_integral_rows(&a.map(rot), ma, &b.map(rot), mb, rows);
    [c * f[0] + s * f[1], -s * f[0] + c * f[1]]
}

fn area_integral_rows(a: &[Vec2; 3], ma: u8, b: &[Vec2; 3], mb: u8, rows: usize) -> Vec2 {
    let (ta, tb) = (Tri::new(a), Tri::new(b));
    let (sa, sb) = (pieces(ma), pieces(mb));
    let ys = a.iter().chain(b.iter()).map(|p| p[1]);
    let ylo = ys.clone().fold(f64::MAX, f64::min);
    let yhi = ys.fold(f64::MIN, f64::max);
    let dy = (yhi - ylo) / rows as f64;
    let mut f = [0.0, 0.0];
    for r in 0..rows {
        let y = ylo + (r as f64 + 0.5) * dy;
        let (la0, la1, lb0, lb1) = (
            ta.bary([0.0, y]),
            ta.bary([1.0, y]),
            tb.bary([0.0, y]),
            tb.bary([1.0, y]),
        );
        for m in (0..3).filter(|&m| (sa >> m) & 1 == 1) {
            for n in (0..3).filter(|&n| (sb >> n) & 1 == 1) {
                let (mut lo, mut hi) = (f64::MIN, f64::MAX);
                let mut cut = |al: f64, be: f64| {
                    if be > 0.0 {
                        lo = lo.max(-al / be);
                    } else if be < 0.0 {
                        hi = hi.min(-al / be);
                    } else if al < 0.0 {
                        hi = f64::MIN;
                    }
                };
                for (l0, l1, k, s) in [(&la0, &la1, m, sa), (&lb0, &lb1, n, sb)] {
                    for o in 0..3 {
                        cut(l0[o], l1[o] - l0[o]); // inside
                        if o != k && (s >> o) & 1 == 1 {
                            // λ_o ≥ λ_k
                            cut(l0[o] - l0[k], (l1[o] - l0[o]) - (l1[k] - l0[k]));
                        }
                    }
                }
                if hi > lo {
                    let w = (hi - lo) * dy;
                    let (ga, gb) = (ta.grad(m), tb.grad(n));
                    f[0] += PN * 3.0 * (ga[0] - gb[0]) * w;
                    f[1] += PN * 3.0 * (ga[1] - gb[1]) * w;
                }
            }
        }
    }
    f
}

/// $p\int_{\partial T\cap O}\varphi_T n_T\,d\Gamma$ over the inner edges of `t` (mask `mt`) inside
/// `other`: the clip interval solved from the affine barycentrics, midpoint rule inside it.
fn inner_edge_traction(t: &[Vec2; 3], mt: u8, other: &[Vec2; 3], n: usize) -> Vec2 {
    let (tt, to) = (Tri::new(t), Tri::new(other));
    let mut f = [0.0, 0.0];
    for i in (0..3).filter(|&i| (mt >> i) & 1 == 0) {
        let (p, q) = (t[i], t[(i + 1) % 3]);
        let at = |s: f64| [p[0] + s * (q[0] - p[0]), p[1] + s * (q[1] - p[1])];
        let (l0, l1) = (to.bary(p), to.bary(q));
        let (mut s0, mut s1) = (0.0f64, 1.0f64);
        for k in 0..3 {
            let (x, y) = (l0[k], l1[k]);
            if x < 0.0 && y < 0.0 {
                s1 = -1.0;
            } else if x < 0.0 {
                s0 = s0.max(x / (x - y));
            } else if y < 0.0 {
                s1 = s1.min(x / (x - y));
            }
        }
        if s1 <= s0 {
            continue;
        }
        let ds = (s1 - s0) / n as f64;
        let integral: f64 = (0..n)
            .map(|j| phi(&tt, mt, at(s0 + (j as f64 + 0.5) * ds)).max(0.0) * ds)
            .sum();
        // outward normal × edge length (counter-clockwise triangle)
        let nl = [q[1] - p[1], -(q[0] - p[0])];
        f[0] += PN * integral * nl[0];
        f[1] += PN * integral * nl[1];
    }
    f
}

#[test]
fn masked_total_force_matches_quadrature() {
    // exact total on a: area integral − p∫_{inner ∂A ∩ B} φ_a n_a + p∫_{inner ∂B ∩ A} φ_b n_b
    // (module docs of masked.rs)
    for (a, ma, b, mb) in masked_pairs().into_iter().step_by(9) {
        let (mut fa, mut fb) = (Z, Z);
        assert!(normal_forces_masked(&a, ma, &b, mb, PN, &mut fa, &mut fb));
        let sa = add_all(&fa, &Z);
        let area = area_integral_on_a(&a, ma, &b, mb, 20_000);
        let ta = inner_edge_traction(&a, ma, &b, 20_000);
        let tb = inner_edge_traction(&b, mb, &a, 20_000);
        let q = [area[0] - ta[0] + tb[0], area[1] - ta[1] + tb[1]];
        let n = (q[0] * q[0] + q[1] * q[1])
            .sqrt()
            .max(1e-3 * fmax(&fa, &fb));
        assert!(
            ((sa[0] - q[0]).powi(2) + (sa[1] - q[1]).powi(2)).sqrt() < 1e-5 * n,
            "masks {ma:03b} {mb:03b}: kernel {sa:?} vs quadrature {q:?}"
        );
    }
}

/// Body B: quadrilateral N (0, 0), L (−1, −0.1), I (0, −1.5), R (1, −0.1) split by the inner edge
/// N–I into two surface triangles with two boundary edges each (the body potential is continuous
/// across N–I: the tent $3\min(s, 1-s)$ on both sides). Contactor: a narrow wedge whose vertex
/// pokes 0.2 into B at N, `x0` off the inner edge, straddling it.
fn trap(x0: f64) -> ([[Vec2; 3]; 2], [u8; 2], [Vec2; 3]) {
    let (n, l, i, r) = ([0.0, 0.0], [-1.0, -0.1], [0.0, -1.5], [1.0, -0.1]);
    // T1 = (N, L, I): N→L, L→I on the outline, I→N inner; T2 = (N, I, R): N→I inner
    let body = [[n, l, i], [n, i, r]];
    let masks = [0b011, 0b110];
    let c = [[x0, -0.2], [x0 + 0.1, 1.0], [x0 - 0.1, 1.0]];
    assert!(body.iter().all(|t| area2(t) > 0.0) && area2(&c) > 0.0);
    (body, masks, c)
}

/// Summed normal force on the contactor of its pairs with both body triangles.
fn force_on_contactor(body: &[[Vec2; 3]; 2], masks: [u8; 2], c: &[Vec2; 3]) -> Vec2 {
    let law = ContactLaw {
        pn: PN,
        pt: 0.0,
        mu: 0.0,
        model: TangentialModel::Fdem,
    };
    let mut f = [0.0, 0.0];
    for (t, m) in body.iter().zip(masks) {
        let (mut fc, mut ft) = (Z, Z);
        pair_forces_masked(
            c,
            0b111,
            &Z,
            t,
            m,
            &Z,
            &law,
            1e-6,
            &mut [0.0; 6],
            &mut fc,
            &mut ft,
        );
        let s = add_all(&fc, &Z);
        f[0] += s[0];
        f[1] += s[1];
    }
    f
}

#[test]
fn trap_at_inner_edge_is_gone() {
    let (body, masks, c) = trap(0.01);
    // outward normal of B at N: +y; the vertex sits at x = 0.01, the inner edge at x = 0
    let old = force_on_contactor(&body, [0b111; 2], &c);
    let new = force_on_contactor(&body, masks, &c);
    println!("old kernel: {old:?}, masked: {new:?}");
    // old: the x-force pulls the vertex onto the inner edge and exceeds the outward push; the
    // mirrored position is pulled back the other way (a valley along the inner edge)
    assert!(
        old[0] < 0.0 && old[0].abs() > old[1] && old[1] > 0.0,
        "{old:?}"
    );
    let (_, _, c_mirror) = trap(-0.01);
    assert!(force_on_contactor(&body, [0b111; 2], &c_mirror)[0] > 0.0);
    // masked: pushes the contactor out of B, the outward component dominant (the small x part is
    // the normal of the nearby boundary edge N–R, pointing away from the inner edge)
    assert!(new[1] > 0.0 && new[1] > 5.0 * new[0].abs(), "{new:?}");
    assert!(new[0] >= 0.0 && new[1] > 1.5 * old[1]);
    // continuous body potential: the per-pair inner-edge terms cancel, and the total equals the
    // area integral p∫(∇φ_c − ∇Φ_B) over C ∩ B
    let mut q = [0.0, 0.0];
    for (t, m) in body.iter().zip(masks) {
        let a = area_integral_on_a(&c, 0b111, t, m, 20_000);
        q[0] += a[0];
        q[1] += a[1];
    }
    let err = ((new[0] - q[0]).powi(2) + (new[1] - q[1]).powi(2)).sqrt();
    assert!(err < 1e-5 * new[1], "{new:?} vs {q:?}");
    // and each pair alone does carry an inner-edge term (so per pair they differ)
    let (mut fc, mut ft) = (Z, Z);
    normal_forces_masked(&c, 0b111, &body[0], masks[0], PN, &mut fc, &mut ft);
    let a0 = area_integral_on_a(&c, 0b111, &body[0], masks[0], 20_000);
    let s = add_all(&fc, &Z);
    assert!((s[0] - a0[0]).abs() > 1e-3 * new[1]);
}

#[test]
fn masked_separated_pairs_give_exactly_zero() {
    let law = law();
    let a = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
    for b in [
        [[5.0, 5.0], [6.0, 5.0], [5.0, 6.0]],
        [[0.8, 0.8], [1.5, 0.6], [1.2, 1.4]],
        [[1.0, 0.0], [2.0, 0.0], [1.5, 1.0]],
    ] {
        for (ma, mb) in [(1, 2), (4, 3), (7, 5), (6, 1)] {
            let (mut fa, mut fb) = (Z, Z);
            let mut slip = [1e-3; 6];
            let o = pair_forces_masked(
                &a, ma, &Z, &b, mb, &Z, &law, 1e-5, &mut slip, &mut fa, &mut fb,
            );
            assert!(!o.touching);
            assert_eq!((o.depth, o.potential), (0.0, 0.0));
            assert_eq!(slip, [0.0; 6]);
            assert_eq!((fa, fb), (Z, Z));
            assert!(!normal_forces_masked(&a, ma, &b, mb, PN, &mut fa, &mut fb));
            assert_eq!(pair_energy_masked(&a, ma, &b, mb, PN), 0.0);
        }
    }
}

#[test]
fn masked_depth_measures_to_boundary_edges() {
    // b's vertex (0.5, 0.1) lies inside a: 0.1 from a's base (edge 0), ~0.45 from its left edge
    // (edge 2), ~0.35 from its right edge (edge 1)
    let a = [[0.0, 0.0], [1.0, 0.0], [0.3, 1.0]];
    let b = [[0.5, 0.1], [0.9, 3.0], [0.6, 3.0]];
    let law = law();
    let depth = |ma: u8| {
        let (mut fa, mut fb) = (Z, Z);
        pair_forces_masked(
            &a,
            ma,
            &Z,
            &b,
            0b111,
            &Z,
            &law,
            1e-6,
            &mut [0.0; 6],
            &mut fa,
            &mut fb,
        )
        .depth
    };
    let dist = |p: Vec2, q: Vec2, x: Vec2| {
        cross([q[0] - p[0], q[1] - p[1]], [x[0] - p[0], x[1] - p[1]])
            / (q[0] - p[0]).hypot(q[1] - p[1])
    };
    let v = b[0];
    assert!((depth(0b111) - 0.1).abs() < 1e-12);
    assert!((depth(0b100) - dist(a[2], a[0], v)).abs() < 1e-12);
    assert!((depth(0b010) - dist(a[1], a[2], v)).abs() < 1e-12);
    assert!((depth(0b110) - dist(a[1], a[2], v)).abs() < 1e-12);
}
