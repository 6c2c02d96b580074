//! The cost of a case, estimated before anything is drawn or meshed, and the limits that keep
//! `fdem check`, `fdem generate` and `fdem run` bounded in time and memory
//! ([`crate::case::defaults`]; documented in `docs/case-format.md`, "Limits").
//!
//! The estimates are on the low side, so that a case is refused only when it is certainly too
//! large:
//! * particles of class `i`: its solid area `w_i (1 − n) W H` (eqs. 1–3) over the expected
//!   particle area of the class (`polygon_gen::expected_particle_area`);
//! * triangles of class `i`: its solid area over the area `(√3/4) s²` of an equilateral triangle
//!   of the target edge `s = element_size · 2a`, with the mean of `a²` over the class (the mesher
//!   makes about twice as many);
//! * walls: their area over the triangle of their target edge (the wall thickness, at most twice
//!   the finest class's element); explicit bodies: their area over the triangle of theirs, or
//!   their outline over 6 s if more (a thin spike has little area: one of 3.9 km at s = 3.1 mm
//!   meshed into 1.56 M triangles, one per 1.6 s of outline, where its area gave 2·10⁵).

use crate::case::defaults::{MAX_PARTICLES, MAX_SHEAR_DISPLACEMENT_FRACTION, MAX_TRIANGLES};
use crate::case::{BodySpec, Case, Container, SampleSpec};
use crate::error::CaseError;
use crate::geom;
use crate::sample::grading::{prepare_classes, SizeClass};
use crate::sample::polygon_gen::{expected_particle_area, ShapeParams};

/// The estimated size of a case.
#[derive(Debug, Clone, PartialEq)]
pub struct Cost {
    /// Particles of the generated sample.
    pub particles: f64,
    /// Triangles of the particles.
    pub particle_triangles: f64,
    /// Triangles of the container walls.
    pub wall_triangles: f64,
    /// Triangles of each explicit body, in case order.
    pub body_triangles: Vec<f64>,
}

impl Cost {
    /// All triangles.
    pub fn triangles(&self) -> f64 {
        self.particle_triangles + self.wall_triangles + self.body_triangles.iter().sum::<f64>()
    }
}

/// Area of the equilateral triangle of edge `s`.
fn tri_area(s: f64) -> f64 {
    0.25 * 3f64.sqrt() * s * s
}

/// The size of the case, estimated from its keys alone (cheap: no drawing, no meshing).
pub fn estimate(case: &Case) -> Cost {
    let mut cost = Cost {
        particles: 0.0,
        particle_triangles: 0.0,
        wall_triangles: 0.0,
        body_triangles: case
            .bodies
            .iter()
            .map(|b| body_triangles(case, b))
            .collect(),
    };
    if let Some(s) = &case.sample {
        let es = case.mesh.element_size;
        let shape = ShapeParams {
            sides: s.sides,
            min_ellipticity: s.min_ellipticity,
            angle_jitter: s.angle_jitter,
        };
        let solid = (1.0 - s.porosity) * s.width * s.height;
        let classes = sample_classes(s);
        for c in &classes {
            let (r1, r2) = (0.5 * c.d_min, 0.5 * c.d_max);
            let area = c.fraction * solid;
            cost.particles += area / expected_particle_area(r1, r2, &shape);
            let mean_a2 = (r1 * r1 + r1 * r2 + r2 * r2) / 3.0;
            cost.particle_triangles += area / tri_area(es * 2.0 * mean_a2.sqrt());
        }
        if s.walls {
            let finest = classes
                .iter()
                .map(|c| c.d_max)
                .fold(f64::INFINITY, f64::min);
            let t = s.wall_thickness;
            let edge = t.min(2.0 * es * finest);
            let area = match s.container {
                Container::Box => 2.0 * (s.width + 2.0 * t) * t + 2.0 * s.height * t,
                // lower (bottom, two sides to mid-height), upper (two wide sides), platen
                Container::ShearBox => {
                    let tu = t + MAX_SHEAR_DISPLACEMENT_FRACTION * s.width;
                    (s.width + 2.0 * t) * t
                        + s.height * t
                        + 2.0 * tu * (0.5 * s.height + 2.0 * t)
                        + s.width * t
                }
            };
            cost.wall_triangles = area / tri_area(edge);
        }
    }
    cost
}

fn sample_classes(s: &SampleSpec) -> Vec<SizeClass> {
    let raw: Vec<SizeClass> = s
        .grading
        .iter()
        .map(|g| SizeClass {
            d_min: g.d[0],
            d_max: g.d[1],
            fraction: g.fraction,
        })
        .collect();
    prepare_classes(&raw, s.d_min_cut)
}

fn body_triangles(case: &Case, b: &BodySpec) -> f64 {
    let mut diameter: f64 = 0.0;
    for (i, p) in b.polygon.iter().enumerate() {
        for q in &b.polygon[i + 1..] {
            diameter = diameter.max(geom::dist(*p, *q));
        }
    }
    let size = b.element_size.unwrap_or(case.mesh.element_size * diameter);
    // a long thin body (a spike) has little area but a long outline (module doc)
    let n = b.polygon.len();
    let perimeter: f64 = (0..n)
        .map(|i| geom::dist(b.polygon[i], b.polygon[(i + 1) % n]))
        .sum();
    let by_area = geom::signed_area(&b.polygon).abs() / tri_area(size);
    by_area.max(perimeter / (6.0 * size))
}

/// True when `v` is within `limit` (a non-finite estimate never is).
fn within(v: f64, limit: f64) -> bool {
    v.is_finite() && v <= limit
}

/// The estimate, or an error naming the key that makes the case too large and the limit.
pub fn check(case: &Case) -> Result<Cost, CaseError> {
    let cost = estimate(case);
    let err = |key: &str, msg: String| Err(case.source.error(key, msg));
    if !within(cost.particles, MAX_PARTICLES) {
        return err(
            "sample.box",
            format!(
                "the sample would have about {:.2e} particles, more than fdem's limit of {MAX_PARTICLES:.0e} (docs/case-format.md, Limits): use a smaller sample.box or a coarser grading",
                cost.particles
            ),
        );
    }
    let total = cost.triangles();
    if !within(total, MAX_TRIANGLES) {
        let what = format!(
            "the case would have about {total:.2e} triangles, more than fdem's limit of {MAX_TRIANGLES:.0e} (docs/case-format.md, Limits)"
        );
        // name the largest contributor (a non-finite estimate counts as the largest)
        let big = |v: f64| if v.is_nan() { f64::INFINITY } else { v };
        let (bi, bt) = cost
            .body_triangles
            .iter()
            .map(|&t| big(t))
            .enumerate()
            .fold(
                (usize::MAX, -1.0),
                |m, (i, t)| if t > m.1 { (i, t) } else { m },
            );
        let (pt, wt) = (big(cost.particle_triangles), big(cost.wall_triangles));
        let k = if bi != usize::MAX && bt >= pt && bt >= wt {
            2
        } else if wt > pt {
            1
        } else {
            0
        };
        return match k {
            0 => err(
                "mesh.element_size",
                format!("{what}: use a larger mesh.element_size or a smaller sample.box"),
            ),
            1 => err(
                "sample.wall_thickness",
                format!("{what}: the walls' elements are as large as sample.wall_thickness (at most twice the finest particle's); use thicker walls or a smaller sample.box"),
            ),
            _ => {
                let b = &case.bodies[bi];
                let key = match b.element_size {
                    Some(_) => format!("body.{}.element_size", b.name),
                    None => format!("body.{}.polygon", b.name),
                };
                err(&key, format!("{what}: body {} alone would have about {bt:.2e}; use a larger element_size for it", b.name))
            }
        };
    }
    Ok(cost)
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str = "[materials.rock]\n[sample]\nbox = [0.12, 0.12]\nporosity = 0.2\ngrading = [{ d = [0.015, 0.025], fraction = 0.5 }, { d = [0.008, 0.015], fraction = 0.5 }]\n[mesh]\nelement_size = 0.3\n";

    #[test]
    fn estimate_is_below_the_real_counts_and_not_far() {
        for (text, set) in [(SMALL, None), (SMALL, Some("element_size = 0.15"))] {
            let text = match set {
                Some(s) => text.replace("element_size = 0.3", s),
                None => text.to_string(),
            };
            let case = crate::case::from_text("c.toml", &text).unwrap();
            let cost = check(&case).unwrap();
            let scene = crate::scene::build(&case).unwrap();
            let particles = scene.sample.as_ref().unwrap().particles as f64;
            let tris = scene.triangles() as f64;
            // the estimates are on the low side, within a factor of 3
            assert!(
                cost.particles > particles / 1.5 && cost.particles < particles * 1.5,
                "{} vs {particles}",
                cost.particles
            );
            assert!(
                cost.triangles() <= tris && cost.triangles() > tris / 3.0,
                "{} vs {tris}",
                cost.triangles()
            );
        }
    }

    #[test]
    fn too_many_particles_or_triangles_name_the_key() {
        let big = SMALL.replace("box = [0.12, 0.12]", "box = [60.0, 60.0]");
        let case = crate::case::from_text("c.toml", &big).unwrap();
        let e = check(&case).unwrap_err().to_string();
        assert!(
            e.contains("sample.box") && e.contains("particles") && e.contains("1e6"),
            "{e}"
        );
        let fine = SMALL.replace("element_size = 0.3", "element_size = 0.0005");
        let case = crate::case::from_text("c.toml", &fine).unwrap();
        let e = check(&case).unwrap_err().to_string();
        assert!(
            e.contains("mesh.element_size") && e.contains("triangles") && e.contains("5e6"),
            "{e}"
        );
        let body = "[materials.rock]\n[[body]]\nname = \"slab\"\npolygon = [[0.0, 0.0], [100.0, 0.0], [100.0, 100.0], [0.0, 100.0]]\nelement_size = 0.01\n";
        let case = crate::case::from_text("c.toml", body).unwrap();
        let e = check(&case).unwrap_err().to_string();
        assert!(
            e.contains("body.slab.element_size") && e.contains("5e6"),
            "{e}"
        );
    }
}
