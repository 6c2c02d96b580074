//! Tests of the contact kernels (potential, energy consistency, balance, friction, speed).

use super::friction::coulomb;
use super::potential::{clip_integrate, normal_ordering, EdgeHit, PairGeom, Tri};
use super::*;
use crate::geom::{cross, Vec2};

pub(super) const PN: f64 = 1e9;

/// splitmix64: deterministic test randomness without an RNG API.
pub(super) struct Mix(pub u64);
impl Mix {
    pub(super) fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
    pub(super) fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

pub(super) fn area2(t: &[Vec2; 3]) -> f64 {
    cross(
        [t[1][0] - t[0][0], t[1][1] - t[0][1]],
        [t[2][0] - t[0][0], t[2][1] - t[0][1]],
    )
}

/// A random, not too flat, counter-clockwise triangle around `c` of size ~`r`.
pub(super) fn random_tri(rng: &mut Mix, c: Vec2, r: f64) -> [Vec2; 3] {
    loop {
        let t = [0, 1, 2].map(|_| [c[0] + rng.range(-r, r), c[1] + rng.range(-r, r)]);
        let a2 = area2(&t);
        let lmax = (0..3)
            .map(|i| {
                let (p, q) = (t[i], t[(i + 1) % 3]);
                ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt()
            })
            .fold(0.0, f64::max);
        // smallest altitude at least 15 % of the longest edge
        if a2.abs() > 0.15 * lmax * lmax {
            return if a2 > 0.0 { t } else { [t[0], t[2], t[1]] };
        }
    }
}

/// Random overlapping pairs plus the three named configurations.
pub(super) fn pairs() -> Vec<([Vec2; 3], [Vec2; 3])> {
    let mut rng = Mix(2024);
    let mut v = Vec::new();
    while v.len() < 40 {
        let a = random_tri(&mut rng, [0.3, -0.2], 1.0);
        let c = [rng.range(-0.2, 0.8), rng.range(-0.7, 0.3)];
        let b = random_tri(&mut rng, c, 0.8);
        if pair_energy(&a, &b, 1.0) > 1e-4 {
            v.push((a, b));
        }
    }
    // vertex of b inside a, nothing else
    let a = [[0.0, 0.0], [2.0, 0.1], [0.9, 1.7]];
    v.push((a, [[1.0, 0.6], [2.5, 1.8], [0.8, 2.6]]));
    // edge crossing: hexagram, no vertex inside the other
    let s3 = 3f64.sqrt() / 2.0;
    let a = [[1.0, 0.0], [-0.5, s3], [-0.5, -s3]];
    let b = a.map(|p| [-p[0] + 0.05, -p[1] + 0.02]);
    v.push((a, b));
    // nested: b entirely inside a
    v.push((
        [[-1.0, -1.0], [2.0, -0.8], [0.2, 2.0]],
        [[0.1, 0.0], [0.5, 0.1], [0.2, 0.4]],
    ));
    v
}

pub(super) fn add_all(f: &[Vec2; 3], g: &[Vec2; 3]) -> Vec2 {
    let mut s = [0.0, 0.0];
    for p in f.iter().chain(g.iter()) {
        s[0] += p[0];
        s[1] += p[1];
    }
    s
}

pub(super) fn fmax(f: &[Vec2; 3], g: &[Vec2; 3]) -> f64 {
    f.iter()
        .chain(g.iter())
        .flatten()
        .fold(0.0f64, |m, v| m.max(v.abs()))
}

#[test]
fn parallel_edge_integral_is_exact() {
    // target of height h = 0.8 over its base; contactor edge of length 0.4 at depth δ above it
    let t = [[0.0, 0.0], [1.0, 0.0], [0.5, 0.8]];
    let tt = Tri::new(&t);
    for delta in [1e-4, 3e-3, 0.05] {
        let c = [[0.5, -0.5], [0.7, delta], [0.3, delta]];
        let lam = c.map(|p| tt.bary(p));
        let hit = clip_integrate(&lam[1], &lam[2]);
        let (l, h) = (0.4, 0.8);
        let expect = 3.0 * delta * l / h;
        assert!(
            (l * hit.i0 - expect).abs() < 1e-12 * expect,
            "{}",
            l * hit.i0
        );
        assert_eq!((hit.s0, hit.s1), (0.0, 1.0));
        // φ constant along the edge: first moment is half the integral
        assert!((hit.i1 - 0.5 * hit.i0).abs() < 1e-15);
        // force of that edge alone: p L I0 along −n (down), reaction equal and opposite
        let tc = Tri::new(&c);
        let only = [EdgeHit::default(), hit, EdgeHit::default()];
        let (mut fc, mut ft) = ([[0.0; 2]; 3], [[0.0; 2]; 3]);
        normal_ordering(
            &tc,
            &tt,
            &lam,
            &only,
            &[EdgeHit::default(); 3],
            PN,
            &mut fc,
            &mut ft,
        );
        let sc = add_all(&fc, &[[0.0; 2]; 3]);
        let st = add_all(&ft, &[[0.0; 2]; 3]);
        assert!(sc[0].abs() < 1e-12 * PN * expect);
        assert!((sc[1] + PN * expect).abs() < 1e-12 * PN * expect);
        assert!((st[1] - PN * expect).abs() < 1e-12 * PN * expect && st[0].abs() < 1e-3);
        // shares: equal at both nodes
        assert!((fc[1][1] - fc[2][1]).abs() < 1e-9 * PN * expect);
    }
}

#[test]
fn clipped_integral_matches_quadrature() {
    // a general edge crossing the target: compare with a fine midpoint rule
    let t = Tri::new(&[[0.0, 0.0], [1.0, 0.1], [0.3, 0.9]]);
    let (a, b) = ([-0.2, 0.3], [1.1, 0.5]);
    let hit = clip_integrate(&t.bary(a), &t.bary(b));
    let n = 200_000;
    let (mut q0, mut q1) = (0.0, 0.0);
    for i in 0..n {
        let s = (i as f64 + 0.5) / n as f64;
        let l = t.bary([a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])]);
        let phi = 3.0 * l[0].min(l[1]).min(l[2]).max(0.0);
        q0 += phi / n as f64;
        q1 += phi * s / n as f64;
    }
    assert!((hit.i0 - q0).abs() < 1e-8, "{} {}", hit.i0, q0);
    assert!((hit.i1 - q1).abs() < 1e-8, "{} {}", hit.i1, q1);
}

#[test]
fn clipped_integrals_match_quadrature_for_random_edges() {
    // exercises the one-, two- and three-piece envelope branches, clipping on either end,
    // and an edge along a median (two barycentrics equal everywhere)
    let mut rng = Mix(77);
    let t = Tri::new(&[[0.0, 0.0], [1.0, 0.0], [0.35, 0.8]]);
    let g = t.centroid();
    let mut edges = vec![([0.0, 0.0], [2.0 * g[0], 2.0 * g[1]]), (g, [1.0, 0.0])];
    for _ in 0..60 {
        edges.push((
            [rng.range(-0.3, 1.3), rng.range(-0.3, 1.1)],
            [rng.range(-0.3, 1.3), rng.range(-0.3, 1.1)],
        ));
    }
    for (a, b) in edges {
        let hit = clip_integrate(&t.bary(a), &t.bary(b));
        let n = 100_000;
        let (mut q0, mut q1) = (0.0, 0.0);
        for i in 0..n {
            let s = (i as f64 + 0.5) / n as f64;
            let l = t.bary([a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])]);
            let phi = 3.0 * l[0].min(l[1]).min(l[2]).max(0.0);
            q0 += phi / n as f64;
            q1 += phi * s / n as f64;
        }
        assert!(
            (hit.i0 - q0).abs() < 1e-7,
            "{a:?} {b:?}: {} vs {q0}",
            hit.i0
        );
        assert!(
            (hit.i1 - q1).abs() < 1e-7,
            "{a:?} {b:?}: {} vs {q1}",
            hit.i1
        );
    }
}

/// $p\int_\Omega(\nabla\varphi_a - \nabla\varphi_b)\,dA$ by rows: on each row the 3 × 3
/// sub-triangle intersections are x-intervals (exact), rows by the midpoint rule.
fn brute_force_on_a(a: &[Vec2; 3], b: &[Vec2; 3], rows: usize) -> Vec2 {
    let (ta, tb) = (Tri::new(a), Tri::new(b));
    let ylo = a
        .iter()
        .chain(b.iter())
        .map(|p| p[1])
        .fold(f64::MAX, f64::min);
    let yhi = a
        .iter()
        .chain(b.iter())
        .map(|p| p[1])
        .fold(f64::MIN, f64::max);
    let dy = (yhi - ylo) / rows as f64;
    let mut f = [0.0, 0.0];
    for r in 0..rows {
        let y = ylo + (r as f64 + 0.5) * dy;
        // affine λ along the row: α + β x
        let la0 = ta.bary([0.0, y]);
        let la1 = ta.bary([1.0, y]);
        let lb0 = tb.bary([0.0, y]);
        let lb1 = tb.bary([1.0, y]);
        for m in 0..3 {
            for n in 0..3 {
                let (mut lo, mut hi) = (f64::MIN, f64::MAX);
                let mut cut = |al: f64, be: f64| {
                    // al + be x >= 0
                    if be > 0.0 {
                        lo = lo.max(-al / be);
                    } else if be < 0.0 {
                        hi = hi.min(-al / be);
                    } else if al < 0.0 {
                        hi = f64::MIN;
                    }
                };
                for (l0, l1, k) in [(&la0, &la1, m), (&lb0, &lb1, n)] {
                    let (o1, o2) = ((k + 1) % 3, (k + 2) % 3);
                    cut(l0[k], l1[k] - l0[k]); // λ_k >= 0
                    cut(l0[o1] - l0[k], (l1[o1] - l0[o1]) - (l1[k] - l0[k])); // λ_o1 >= λ_k
                    cut(l0[o2] - l0[k], (l1[o2] - l0[o2]) - (l1[k] - l0[k]));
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

#[test]
fn total_force_matches_area_integral() {
    for (a, b) in pairs().into_iter().step_by(4) {
        let (mut fa, mut fb) = ([[0.0; 2]; 3], [[0.0; 2]; 3]);
        assert!(normal_forces(&a, &b, PN, &mut fa, &mut fb));
        let sa = add_all(&fa, &[[0.0; 2]; 3]);
        let q = brute_force_on_a(&a, &b, 20_000);
        let n = (q[0] * q[0] + q[1] * q[1])
            .sqrt()
            .max(1e-3 * fmax(&fa, &fb));
        assert!(
            // spec asks 1e-3; the row quadrature is good to ~1e-6
            ((sa[0] - q[0]).powi(2) + (sa[1] - q[1]).powi(2)).sqrt() < 1e-5 * n,
            "kernel {sa:?} vs quadrature {q:?}"
        );
    }
}

pub(super) fn moment(x: &[Vec2; 3], f: &[Vec2; 3]) -> f64 {
    (0..3).map(|i| cross(x[i], f[i])).sum()
}

#[test]
fn forces_and_moments_balance() {
    let mut rng = Mix(99);
    let law = ContactLaw {
        pn: PN,
        pt: 0.5 * PN,
        mu: 0.6,
        model: TangentialModel::Fdem,
    };
    for (a, b) in pairs() {
        for friction in [false, true] {
            let (mut fa, mut fb) = ([[0.0; 2]; 3], [[0.0; 2]; 3]);
            if friction {
                let va = [0, 1, 2].map(|_| [rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)]);
                let vb = [0, 1, 2].map(|_| [rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)]);
                let mut slip = [0.0; 6].map(|_| rng.range(-1e-3, 1e-3));
                let o = pair_forces(&a, &va, &b, &vb, &law, 1e-4, &mut slip, &mut fa, &mut fb);
                assert!(o.touching);
            } else {
                assert!(normal_forces(&a, &b, PN, &mut fa, &mut fb));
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
fn normal_forces_are_minus_energy_gradient() {
    for (a, b) in pairs() {
        let (mut fa, mut fb) = ([[0.0; 2]; 3], [[0.0; 2]; 3]);
        normal_forces(&a, &b, PN, &mut fa, &mut fb);
        let scale = fmax(&fa, &fb);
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
                        pair_energy(&a2, &b2, PN)
                    };
                    let g = (e(h) - e(-h)) / (2.0 * h);
                    let f = if tri == 0 { fa[i][c] } else { fb[i][c] };
                    assert!(
                        (f + g).abs() < 1e-5 * scale,
                        "tri {tri} node {i} comp {c}: f = {f}, -dE/dx = {}, scale {scale}",
                        -g
                    );
                }
            }
        }
    }
}

#[test]
fn barycentric_distribution_alone_is_not_conservative() {
    // documents why the dilation correction exists: without it the target forces differ from
    // −∂E/∂x by E_t ∇λ_k
    let (a, b) = pairs()[40];
    let g = PairGeom::new(&a, &b).unwrap();
    let (mut fa, mut fb) = ([[0.0; 2]; 3], [[0.0; 2]; 3]);
    let e_b = normal_ordering(&g.ta, &g.tb, &g.lab, &g.ha, &g.hb, PN, &mut fa, &mut fb);
    let mut fb_y2d = fb;
    for (k, f) in fb_y2d.iter_mut().enumerate() {
        let gk = g.tb.grad(k);
        f[0] += e_b * gk[0];
        f[1] += e_b * gk[1];
    }
    let diff: f64 = (0..3)
        .map(|k| (fb_y2d[k][0] - fb[k][0]).abs() + (fb_y2d[k][1] - fb[k][1]).abs())
        .sum();
    assert!(diff > 1e-3 * fmax(&fa, &fb));
    // and E_a + E_b from the boundary equals the clipped-polygon energy
    let (mut fa2, mut fb2) = ([[0.0; 2]; 3], [[0.0; 2]; 3]);
    let e_a = normal_ordering(&g.tb, &g.ta, &g.lba, &g.hb, &g.ha, PN, &mut fb2, &mut fa2);
    let e = pair_energy(&a, &b, PN);
    assert!((e_a + e_b - e).abs() < 1e-10 * e);
}

#[test]
fn outcome_potential_equals_pair_energy() {
    let law = ContactLaw {
        pn: PN,
        pt: PN,
        mu: 0.5,
        model: TangentialModel::Fdem,
    };
    for (a, b) in pairs() {
        let (mut fa, mut fb) = ([[0.0; 2]; 3], [[0.0; 2]; 3]);
        let z = [[0.0; 2]; 3];
        let o = pair_forces(&a, &z, &b, &z, &law, 1e-5, &mut [0.0; 6], &mut fa, &mut fb);
        let e = pair_energy(&a, &b, PN);
        assert!(
            (o.potential - e).abs() < 1e-10 * e,
            "{} vs {e}",
            o.potential
        );
    }
}

#[test]
fn collinear_edges_are_counted_once() {
    // b sits inside a with its bottom edge exactly on a's bottom edge line (same side)
    let a = [[0.0, 0.0], [2.0, 0.0], [1.0, 1.5]];
    let b = [[0.5, 0.0], [1.5, 0.0], [1.0, 0.4]];
    let (mut fa, mut fb) = ([[0.0; 2]; 3], [[0.0; 2]; 3]);
    let z = [[0.0; 2]; 3];
    let law = ContactLaw {
        pn: PN,
        pt: 0.0,
        mu: 0.0,
        model: TangentialModel::Fdem,
    };
    let o = pair_forces(&a, &z, &b, &z, &law, 1e-5, &mut [0.0; 6], &mut fa, &mut fb);
    let e = pair_energy(&a, &b, PN);
    assert!(
        (o.potential - e).abs() < 1e-10 * e,
        "{} vs {e}",
        o.potential
    );
    // opposite sides, touching along a common edge: no force, no energy
    let c = [[1.5, 0.0], [0.5, 0.0], [1.0, -0.7]];
    let (mut fa, mut fc) = ([[0.0; 2]; 3], [[0.0; 2]; 3]);
    let o = pair_forces(&a, &z, &c, &z, &law, 1e-5, &mut [0.0; 6], &mut fa, &mut fc);
    assert!(!o.touching && o.potential.abs() < 1e-6 && fmax(&fa, &fc) == 0.0);
}

#[test]
fn separated_pairs_give_exactly_zero() {
    let law = ContactLaw {
        pn: PN,
        pt: PN,
        mu: 0.5,
        model: TangentialModel::Fdem,
    };
    let a = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
    let z = [[0.0; 2]; 3];
    for b in [
        // far apart (bounding boxes)
        [[5.0, 5.0], [6.0, 5.0], [5.0, 6.0]],
        // boxes overlap, separated by a's hypotenuse (separating axis)
        [[0.8, 0.8], [1.5, 0.6], [1.2, 1.4]],
        // touching at a vertex
        [[1.0, 0.0], [2.0, 0.0], [1.5, 1.0]],
    ] {
        let (mut fa, mut fb) = ([[0.0; 2]; 3], [[0.0; 2]; 3]);
        let mut slip = [1e-3; 6];
        let o = pair_forces(&a, &z, &b, &z, &law, 1e-5, &mut slip, &mut fa, &mut fb);
        assert!(!o.touching);
        assert_eq!(o.depth, 0.0);
        assert_eq!(slip, [0.0; 6]);
        assert_eq!(fa, [[0.0; 2]; 3]);
        assert_eq!(fb, [[0.0; 2]; 3]);
        assert!(!normal_forces(&a, &b, PN, &mut fa, &mut fb));
        assert_eq!(pair_energy(&a, &b, PN), 0.0);
    }
}

#[test]
fn depth_is_deepest_vertex_distance() {
    // a's vertex pokes 0.05 into b through b's top edge (y = 0), far from b's other edges
    let b = [[10.0, 0.0], [-10.0, 0.0], [0.0, -8.0]];
    let a = [[-1.0, 1.0], [0.0, -0.05], [1.0, 1.0]];
    let a = if area2(&a) > 0.0 {
        a
    } else {
        [a[0], a[2], a[1]]
    };
    let z = [[0.0; 2]; 3];
    let law = ContactLaw {
        pn: PN,
        pt: PN,
        mu: 0.5,
        model: TangentialModel::Fdem,
    };
    let (mut fa, mut fb) = ([[0.0; 2]; 3], [[0.0; 2]; 3]);
    let o = pair_forces(&a, &z, &b, &z, &law, 1e-5, &mut [0.0; 6], &mut fa, &mut fb);
    assert!(o.touching);
    assert!((o.depth - 0.05).abs() < 1e-12, "{}", o.depth);
}

#[test]
fn swapping_a_and_b_swaps_the_forces() {
    let mut rng = Mix(5);
    let law = ContactLaw {
        pn: PN,
        pt: 0.3 * PN,
        mu: 0.4,
        model: TangentialModel::Fdem,
    };
    for (a, b) in pairs() {
        let va = [0, 1, 2].map(|_| [rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)]);
        let vb = [0, 1, 2].map(|_| [rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)]);
        let s0 = [0.0; 6].map(|_| rng.range(-1e-4, 1e-4));
        let (mut fa, mut fb) = ([[0.0; 2]; 3], [[0.0; 2]; 3]);
        let mut s1 = s0;
        let o1 = pair_forces(&a, &va, &b, &vb, &law, 1e-4, &mut s1, &mut fa, &mut fb);
        let (mut ga, mut gb) = ([[0.0; 2]; 3], [[0.0; 2]; 3]);
        let mut s2 = [s0[3], s0[4], s0[5], s0[0], s0[1], s0[2]];
        let o2 = pair_forces(&b, &vb, &a, &va, &law, 1e-4, &mut s2, &mut gb, &mut ga);
        let scale = fmax(&fa, &fb);
        for i in 0..3 {
            for c in 0..2 {
                assert!((fa[i][c] - ga[i][c]).abs() < 1e-12 * scale);
                assert!((fb[i][c] - gb[i][c]).abs() < 1e-12 * scale);
            }
        }
        for i in 0..3 {
            assert!((s1[i] - s2[i + 3]).abs() < 1e-15 && (s1[i + 3] - s2[i]).abs() < 1e-15);
        }
        assert!((o1.dissipated - o2.dissipated).abs() <= 1e-12 * o1.dissipated.abs().max(1e-300));
        assert_eq!(o1.depth, o2.depth);
        assert!((o1.potential - o2.potential).abs() < 1e-12 * o1.potential);
    }
}

#[test]
fn coulomb_return_mapping() {
    let r = coulomb(1e-3, 1e6, 2e3); // trial −1000, below the cap
    assert_eq!(r.force, -1e3);
    assert_eq!(r.slip, 1e-3);
    assert_eq!(r.dissipated, 0.0);
    let r = coulomb(-5e-3, 1e6, 2e3); // trial +5000 → capped to +2000, slip −2e-3
    assert_eq!(r.force, 2e3);
    assert!((r.slip + 2e-3).abs() < 1e-18);
    assert!((r.dissipated - 2e3 * 3e-3).abs() < 1e-9);
    assert!((r.energy - 0.5 * 1e6 * 4e-6).abs() < 1e-9);
    let r = coulomb(1e-3, 1e6, 0.0); // frictionless
    assert_eq!((r.force, r.slip, r.dissipated), (0.0, 0.0, 0.0));
}

/// Per-edge friction model of the docs, evaluated independently of the kernel's loop:
/// `(F_n, k_t, slip rate, unit tangent, ordering)` of every edge in contact.
fn friction_edges(
    a: &[Vec2; 3],
    b: &[Vec2; 3],
    law: &ContactLaw,
    va: Vec2,
) -> Vec<(f64, f64, f64, Vec2, usize)> {
    let g = PairGeom::new(a, b).unwrap();
    let mut out = Vec::new();
    for (o, (c, t, lam, hits)) in [(&g.ta, &g.tb, &g.lab, &g.ha), (&g.tb, &g.ta, &g.lba, &g.hb)]
        .into_iter()
        .enumerate()
    {
        for i in 0..3 {
            let h = hits[i];
            let (p, q) = (c.p[i], c.p[(i + 1) % 3]);
            let l = ((q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2)).sqrt();
            let f_n = law.pn * l * h.i0;
            if f_n <= 0.0 {
                continue;
            }
            let e = [(q[0] - p[0]) / l, (q[1] - p[1]) / l];
            let sm = 0.5 * (h.s0 + h.s1);
            let lm: Vec<f64> = (0..3)
                .map(|k| (1.0 - sm) * lam[i][k] + sm * lam[(i + 1) % 3][k])
                .collect();
            let k = (0..3).min_by(|&x, &y| lm[x].total_cmp(&lm[y])).unwrap();
            let ek = t.e[k];
            let h_t = t.a2 / (ek[0] * ek[0] + ek[1] * ek[1]).sqrt();
            let kt = 3.0 * law.pt * (h.s1 - h.s0) * l / h_t;
            // contactor minus target velocity along the contactor's tangent (b is at rest)
            let sign = if o == 0 { 1.0 } else { -1.0 };
            let rate = sign * (va[0] * e[0] + va[1] * e[1]);
            out.push((f_n, kt, rate, e, o));
        }
    }
    out
}

#[test]
fn friction_sticks_then_slides_and_resets() {
    // target b with a long horizontal top edge (y = 0, edge 0 runs right → left), height 8;
    // contactor a pressed into it by δ with its bottom edge (edge 0, length 0.4); the short
    // lower ends of a's sides and b's top edge inside a are in contact too
    let delta = 1e-3;
    let b = [[10.0, 0.0], [-10.0, 0.0], [0.0, -8.0]];
    let a0 = [[-0.2, -delta], [0.2, -delta], [0.0, 0.5]];
    let law = ContactLaw {
        pn: PN,
        pt: 0.5 * PN,
        mu: 0.5,
        model: TangentialModel::Fdem,
    };
    let (v, dt) = (1.0, 1e-5);
    let va = [[v, 0.0]; 3];
    let vb = [[0.0; 2]; 3];
    let edges = friction_edges(&a0, &b, &law, [v, 0.0]);
    assert_eq!(edges.len(), 4, "a's three edges and b's top edge");
    // a's bottom edge, analytically: F_n = 3 p δ L / h, k_t = 3 p_t L / h, elastic slip limit
    // μ F_n / k_t = μ (p/p_t) δ
    let (fn1, k1) = (edges[0].0, edges[0].1);
    assert!((fn1 - PN * 3.0 * delta * 0.4 / 8.0).abs() < 1e-9 * fn1);
    assert!((k1 - 3.0 * law.pt * 0.4 / 8.0).abs() < 1e-9 * k1);
    let s_cap1 = law.mu * PN / law.pt * delta;
    let mut slip = [0.0; 6];
    let mut dissipated = 0.0;
    let mut x = a0;
    let (mut stuck, mut slid) = (0, 0);
    for n in 1..=400 {
        for p in x.iter_mut() {
            p[0] += v * dt;
        }
        let (mut fa, mut fb) = ([[0.0; 2]; 3], [[0.0; 2]; 3]);
        let o = pair_forces(&x, &va, &b, &vb, &law, dt, &mut slip, &mut fa, &mut fb);
        assert!(o.touching);
        dissipated += o.dissipated;
        let (mut na, mut nb) = ([[0.0; 2]; 3], [[0.0; 2]; 3]);
        normal_forces(&x, &b, PN, &mut na, &mut nb);
        let total = add_all(&fa, &[[0.0; 2]; 3]);
        let normal = add_all(&na, &[[0.0; 2]; 3]);
        let ft = [total[0] - normal[0], total[1] - normal[1]]; // friction on a
                                                               // expected: each edge sticks (|F| = k_t |slip|) until μF_n, then slides at μF_n
        let (mut fx, mut fy, mut diss, mut all_stick, mut all_slide) = (0.0, 0.0, 0.0, true, true);
        for &(f_n, kt, rate, e, ord) in &edges {
            let s = n as f64 * dt * rate;
            let cap = law.mu * f_n;
            let f = -(kt * s.abs()).min(cap) * s.signum();
            let on_a = if ord == 0 { f } else { -f };
            fx += on_a * e[0];
            fy += on_a * e[1];
            diss += cap * (s.abs() - cap / kt).max(0.0);
            if rate != 0.0 {
                all_stick &= kt * s.abs() < cap;
                // sliding already at the start of this step
                all_slide &= kt * (s - dt * rate).abs() > cap;
            }
        }
        let scale = law.mu * normal[1];
        assert!(
            (ft[0] - fx).abs() < 1e-9 * scale && (ft[1] - fy).abs() < 1e-9 * scale,
            "step {n}"
        );
        assert!(
            (dissipated - diss).abs() <= 1e-9 * diss.max(scale * 1e-6),
            "{dissipated} vs {diss}"
        );
        let d = n as f64 * v * dt;
        if all_stick {
            stuck += 1;
            // sticking: slip = distance, F_t = k_t slip, nothing dissipated
            assert!((slip[0] - d).abs() < 1e-15 && (slip[3] - d).abs() < 1e-15);
            assert_eq!(o.dissipated, 0.0);
        }
        if all_slide {
            slid += 1;
            assert!((slip[0] - s_cap1).abs() < 1e-12, "{} vs {s_cap1}", slip[0]);
            // each step dissipates Σ μF_n × the sliding distance along each edge
            let rate_sum: f64 = edges.iter().map(|e| law.mu * e.0 * (e.2 * dt).abs()).sum();
            assert!((o.dissipated - rate_sum).abs() < 1e-9 * rate_sum);
        }
    }
    assert!(stuck > 20 && slid > 50, "{stuck} {slid}");
    // lift a off: slips reset
    let up = x.map(|p| [p[0], p[1] + 0.1]);
    let (mut fa, mut fb) = ([[0.0; 2]; 3], [[0.0; 2]; 3]);
    let o = pair_forces(&up, &va, &b, &vb, &law, dt, &mut slip, &mut fa, &mut fb);
    assert!(!o.touching && slip == [0.0; 6] && o.tangential_energy == 0.0);
}

/// The quick rejects by plain comparisons give the answers of the `f64::min`/`max` forms they
/// replaced, on random boxes with ties, signed zeros and infinities; and the separating-axis
/// test the NaN-ignoring answer of `max`, NaNs included.
#[test]
fn comparison_rejects_match_the_min_max_forms() {
    use super::potential::{bbox_apart, outside_an_edge};
    let mut rng = Mix(5);
    let pick = [0.0, -0.0, 1.0, -1.0, 0.5, f64::INFINITY, f64::NEG_INFINITY];
    let val = |rng: &mut Mix| {
        let u = rng.range(0.0, 1.0);
        if u < 0.5 {
            pick[(rng.range(0.0, 7.0) as usize).min(6)]
        } else {
            rng.range(-1.0, 1.0)
        }
    };
    let (mut apart, mut outside) = (0, 0);
    for _ in 0..20_000 {
        let xa: [Vec2; 3] = [0; 3].map(|_| [val(&mut rng), val(&mut rng)]);
        let xb: [Vec2; 3] = [0; 3].map(|_| [val(&mut rng), val(&mut rng)]);
        let lo = |x: &[Vec2; 3], c: usize| x[0][c].min(x[1][c]).min(x[2][c]);
        let hi = |x: &[Vec2; 3], c: usize| x[0][c].max(x[1][c]).max(x[2][c]);
        let old = hi(&xa, 0) < lo(&xb, 0)
            || hi(&xb, 0) < lo(&xa, 0)
            || hi(&xa, 1) < lo(&xb, 1)
            || hi(&xb, 1) < lo(&xa, 1);
        assert_eq!(bbox_apart(&xa, &xb), old, "{xa:?} {xb:?}");
        apart += old as u32;
        let mut l = [[0.0; 3]; 3];
        for lj in l.iter_mut() {
            for v in lj.iter_mut() {
                *v = if rng.range(0.0, 1.0) < 0.1 {
                    f64::NAN
                } else {
                    val(&mut rng)
                };
            }
        }
        let old = (0..3).any(|k| l[0][k].max(l[1][k]).max(l[2][k]) <= 0.0);
        assert_eq!(outside_an_edge(&l), old, "{l:?}");
        outside += old as u32;
    }
    assert!(apart > 1000 && apart < 19_000 && outside > 1000 && outside < 19_000);
}
