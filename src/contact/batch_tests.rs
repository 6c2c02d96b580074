//! The four-lane kernel against the scalar one, bit for bit (contact/batch.rs module docs).

use super::batch::{may_overlap_x4, pair_forces_x4, Quad};
use super::potential::prefilter;
use super::tests::{random_tri, Mix};
use super::*;
use crate::geom::Vec2;
use wide::f64x4 as L;

/// A pair drawn from one of the configurations the lanes must get right: random overlaps,
/// shared nodes and edges (barycentrics exactly 0), coincident and nested triangles, vertices
/// on edge lines, slivers, boxes apart, and degenerate or inverted triangles.
fn draw(rng: &mut Mix) -> ([Vec2; 3], [Vec2; 3]) {
    let a = random_tri(rng, [0.0, 0.0], 1.0);
    let kind = (rng.next() * 10.0) as u32;
    let b = match kind {
        0 => a,                                            // coincident
        1 => [a[1], a[0], [a[0][0] + 0.3, a[0][1] - 0.9]], // shared edge
        2 => [
            a[2],
            [a[2][0] + 0.5, a[2][1] + 0.1],
            [a[2][0] - 0.1, a[2][1] + 0.7],
        ], // shared node
        3 => {
            // nested, or a vertex on an edge's line
            let g = [(a[0][0] + a[1][0]) / 2.0, (a[0][1] + a[1][1]) / 2.0];
            [g, [g[0] + 0.2, g[1] + 0.3], [g[0] - 0.1, g[1] + 0.2]]
        }
        4 => [a[0], a[1], [a[0][0], a[0][1]]], // degenerate (two nodes equal)
        5 => {
            let t = random_tri(rng, [0.4, 0.1], 0.8);
            [t[0], t[2], t[1]] // inverted
        }
        6 => random_tri(rng, [3.0, 0.0], 0.5), // boxes apart
        _ => {
            let c = [rng.range(-0.8, 0.8), rng.range(-0.8, 0.8)];
            random_tri(rng, c, 0.8)
        }
    };
    // exact values on a grid now and then: ties between lines and breakpoints
    if rng.next() < 0.2 {
        let snap = |t: [Vec2; 3]| t.map(|p| p.map(|c| (c * 8.0).round() / 8.0));
        (snap(a), snap(b))
    } else {
        (a, b)
    }
}

#[test]
fn batch_is_bit_identical_to_the_scalar_kernel() {
    let mut rng = Mix(77);
    let (mut passed, mut touching, mut capped) = (0, 0, 0);
    for round in 0..6_000 {
        let quads: Vec<_> = (0..4).map(|_| draw(&mut rng)).collect();
        let v: Vec<[Vec2; 3]> = (0..8)
            .map(|_| [0; 3].map(|_| [rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)]))
            .collect();
        // lane l: nodes 6l..6l+3 (a) and 6l+3..6l+6 (b)
        let mut x = Vec::new();
        let mut vel = Vec::new();
        for (l, (a, b)) in quads.iter().enumerate() {
            x.extend_from_slice(a);
            x.extend_from_slice(b);
            vel.extend_from_slice(&v[2 * l]);
            vel.extend_from_slice(&v[2 * l + 1]);
        }
        let n = |l: usize, o: u32| {
            let b = 6 * l as u32 + o;
            [b, b + 1, b + 2]
        };
        let na = [n(0, 0), n(1, 0), n(2, 0), n(3, 0)];
        let nb = [n(0, 3), n(1, 3), n(2, 3), n(3, 3)];
        let ok = may_overlap_x4(&x, &na, &nb);
        let law = ContactLaw {
            pn: 2e10,
            pt: if round % 2 == 0 { 1e10 } else { 1e12 },
            mu: 0.0,
            model: if round % 2 == 0 {
                TangentialModel::Fdem
            } else {
                TangentialModel::Y2d
            },
        };
        let mu = [0.5, 0.0, 1.0, 0.25];
        let dt = 1e-5;
        let slip0: [[f64; 6]; 4] = [0; 4]
            .map(|_| [0; 6].map(|_| rng.range(-1e-3, 1e-3) * (rng.next() < 0.7) as u8 as f64));
        let lane = |k: usize| L::new([slip0[0][k], slip0[1][k], slip0[2][k], slip0[3][k]]);
        let q = Quad {
            x: &x,
            v: &vel,
            na,
            nb,
            slip: [lane(0), lane(1), lane(2), lane(3), lane(4), lane(5)],
            mu: L::new(mu),
        };
        let r = pair_forces_x4(&q, &law, dt);
        for (l, (a, b)) in quads.iter().enumerate() {
            let pass = prefilter(a, b).is_some();
            assert_eq!((ok >> l) & 1 == 1, pass, "reject of {a:?} {b:?}");
            if !pass {
                continue; // the driver gives these the separated result; the lane is garbage
            }
            passed += 1;
            let lw = ContactLaw { mu: mu[l], ..law };
            let (mut fa, mut fb) = ([[0.0; 2]; 3], [[0.0; 2]; 3]);
            let mut slip = slip0[l];
            let o = pair_forces(
                a,
                &v[2 * l],
                b,
                &v[2 * l + 1],
                &lw,
                dt,
                &mut slip,
                &mut fa,
                &mut fb,
            );
            let bits = |f: &[Vec2; 3]| f.map(|p| p.map(f64::to_bits));
            let ctx = format!("lane {l} of round {round}: {a:?} {b:?}");
            assert_eq!(bits(&r.fa[l]), bits(&fa), "fa, {ctx}");
            assert_eq!(bits(&r.fb[l]), bits(&fb), "fb, {ctx}");
            for (k, s) in slip.iter().enumerate() {
                assert_eq!(r.slip[k][l].to_bits(), s.to_bits(), "slip {k}, {ctx}");
            }
            let p = &r.out[l];
            assert_eq!(p.touching, o.touching, "{ctx}");
            assert_eq!(p.dissipated.to_bits(), o.dissipated.to_bits(), "{ctx}");
            assert_eq!(
                p.tangential_energy.to_bits(),
                o.tangential_energy.to_bits(),
                "{ctx}"
            );
            assert_eq!(p.potential.to_bits(), o.potential.to_bits(), "{ctx}");
            // depth feeds only a comparison with 0 and reports: equal value (±0 alike)
            assert_eq!(p.depth, o.depth, "{ctx}");
            touching += o.touching as u32;
            capped += (o.dissipated > 0.0) as u32;
        }
    }
    // the configurations were exercised: rejects, contacts, slides
    assert!(
        passed > 8_000 && touching > 6_000 && capped > 500,
        "{passed} {touching} {capped}"
    );
}
