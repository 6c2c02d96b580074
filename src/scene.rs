//! Case → scene: the generated sample (grading → polygons → placement → mesh → inflation, eqs.
//! 1–21), the container walls and the explicit `[[body]]` polygons, each meshed, in a fixed order.
//! Everything here is a pure function of the case and its seed; meshing runs in parallel but
//! collects in particle order, so the thread count never shows in the result.

use crate::case::defaults::MAX_SHEAR_DISPLACEMENT_FRACTION;
use crate::case::{BodySpec, Case, Container, Motion, SampleSpec, WALLS};
use crate::error::CaseError;
use crate::geom::{self, Vec2};
use crate::mesh::{mesh_polygon, TriMesh};
use crate::rng::SeedTree;
use crate::sample::{grading, inflate, placement, polygon_gen};
use rayon::prelude::*;

/// What a scene body is.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub(crate) enum BodyKind {
    /// A generated particle of the given size class.
    Particle { class: u32 },
    /// A container wall (generated, or an explicit body named bottom/left/right/top).
    Wall,
    /// Any other explicit body.
    Body,
}

/// One meshed body of the scene.
#[derive(Debug, Clone)]
pub(crate) struct SceneBody {
    pub name: String,
    /// Cell data `particle`: particles 0.., other bodies after them, walls −1 … −4.
    pub id: i32,
    pub kind: BodyKind,
    pub material: usize,
    pub motion: Motion,
    pub velocity: Vec2,
    /// Circle centre (particles) or polygon centroid.
    pub centre: Vec2,
    /// Current geometry: inflated for particles.
    pub mesh: TriMesh,
    /// Particles only: node positions before inflation (the shrunken sample).
    pub shrunk: Option<Vec<Vec2>>,
}

/// One size class of the generated sample: asked for and achieved.
#[derive(Debug, Clone)]
pub struct ClassReport {
    /// Diameter bounds `[d_min, d_max]` (m).
    pub d: [f64; 2],
    /// Area fraction of the grading (after `d_min_cut`).
    pub fraction_target: f64,
    /// Area fraction of the drawn particles.
    pub fraction_achieved: f64,
    /// Number of particles.
    pub count: usize,
}

/// What the sample generation achieved (`docs/theory.md §7`).
#[derive(Debug, Clone)]
pub struct SampleReport {
    /// The case's porosity n (–).
    pub porosity_target: f64,
    /// From the inflated meshes' area.
    pub porosity_achieved: f64,
    /// Porosity n0 of the shrunken sample (eq. 14, `docs/theory.md §7.4`).
    pub n0: f64,
    /// Inflation factor λ = √((1 − n)/(1 − n0)) (eq. 20).
    pub lambda: f64,
    /// Shrink factor ω of the placement (eq. 13, `docs/theory.md §7.3`).
    pub omega: f64,
    /// Per size class, coarsest first.
    pub classes: Vec<ClassReport>,
    /// Number of generated particles.
    pub particles: usize,
}

/// A case's bodies, meshed, in a fixed order (particles, walls, explicit bodies), and the report
/// of its generated sample; built by [`build`].
#[derive(Debug, Clone, Default)]
pub struct Scene {
    pub(crate) bodies: Vec<SceneBody>,
    /// The generated sample's report (`None`: the case has no `[sample]`).
    pub sample: Option<SampleReport>,
}

impl Scene {
    /// Number of triangles of all bodies.
    pub fn triangles(&self) -> usize {
        self.bodies.iter().map(|b| b.mesh.tris.len()).sum()
    }
    /// Number of nodes of all bodies.
    pub(crate) fn nodes(&self) -> usize {
        self.bodies.iter().map(|b| b.mesh.nodes.len()).sum()
    }

    /// Warnings for the pairs of `[[body]]` entries (not generated particles) that overlap as
    /// placed: the contact penalty pushes them apart at once, which usually inverts an element
    /// in the first steps. Pairs of walls, and pairs of which neither body is free, are left
    /// out (they never push each other); edges that only touch have no overlap area.
    pub(crate) fn overlapping_bodies(&self) -> Vec<String> {
        let outline = |b: &SceneBody| !matches!(b.kind, BodyKind::Particle { .. });
        let tris = |b: &SceneBody| -> Vec<[Vec2; 3]> {
            let n = &b.mesh.nodes;
            let t = b.mesh.tris.iter();
            t.map(|t| [n[t[0] as usize], n[t[1] as usize], n[t[2] as usize]])
                .collect()
        };
        let mut out = Vec::new();
        for (i, a) in self.bodies.iter().enumerate().filter(|(_, b)| outline(b)) {
            for b in self.bodies[i + 1..].iter().filter(|b| outline(b)) {
                let walls = matches!(a.kind, BodyKind::Wall) && matches!(b.kind, BodyKind::Wall);
                let held = a.motion != Motion::Free && b.motion != Motion::Free;
                if walls || held || !geom::bounds_overlap(&a.mesh.nodes, &b.mesh.nodes) {
                    continue;
                }
                let (ta, tb) = (tris(a), tris(b));
                let area = |ts: &[[Vec2; 3]]| -> f64 {
                    ts.iter()
                        .map(|x| geom::tri_area(x[0], x[1], x[2]).abs())
                        .sum()
                };
                let mut shared = 0.0;
                for x in &ta {
                    for y in tb.iter().filter(|y| geom::bounds_overlap(x, *y)) {
                        shared += geom::triangle_overlap_area(x, y);
                    }
                }
                let smaller = area(&ta).min(area(&tb));
                if shared > 1e-9 * smaller {
                    out.push(format!(
                        "bodies '{}' and '{}' overlap as placed ({:.3e} m², {:.1} % of the \
                         smaller): the contact penalty will push them apart at once, which \
                         usually inverts an element in the first steps; move them apart or \
                         let them touch along an edge",
                        a.name,
                        b.name,
                        shared,
                        100.0 * shared / smaller
                    ));
                }
            }
        }
        out
    }
}

/// Largest distance between two vertices: the body's "diameter".
pub(crate) fn diameter(poly: &[Vec2]) -> f64 {
    let mut d: f64 = 0.0;
    for (i, a) in poly.iter().enumerate() {
        for b in &poly[i + 1..] {
            d = d.max(geom::dist(*a, *b));
        }
    }
    d
}

/// The shape parameters of the sample.
pub(crate) fn shape_params(s: &SampleSpec) -> polygon_gen::ShapeParams {
    polygon_gen::ShapeParams {
        sides: s.sides,
        min_ellipticity: s.min_ellipticity,
        angle_jitter: s.angle_jitter,
    }
}

/// Size classes after the fines cut, coarsest first.
pub(crate) fn classes(s: &SampleSpec) -> Vec<grading::SizeClass> {
    let raw: Vec<grading::SizeClass> = s
        .grading
        .iter()
        .map(|g| grading::SizeClass {
            d_min: g.d[0],
            d_max: g.d[1],
            fraction: g.fraction,
        })
        .collect();
    grading::prepare_classes(&raw, s.d_min_cut)
}

/// The particles of the sample drawn from the grading, at full size, not yet placed.
pub(crate) fn draw(
    case: &Case,
    s: &SampleSpec,
) -> (Vec<grading::SizeClass>, Vec<polygon_gen::Particle>) {
    let cls = classes(s);
    let solid = (1.0 - s.porosity) * s.width * s.height;
    let parts =
        polygon_gen::draw_particles(&cls, solid, &shape_params(s), &SeedTree::new(case.run.seed));
    (cls, parts)
}

fn mesh_error(case: &Case, key: &str, what: &str, e: crate::mesh::MeshError) -> CaseError {
    case.source.error(key, format!("cannot mesh {what}: {e:?}"))
}

/// Meshes every particle's full-size local polygon (edge = element_size × its diameter 2a).
pub(crate) fn mesh_particles(
    case: &Case,
    parts: &[polygon_gen::Particle],
) -> Result<Vec<TriMesh>, CaseError> {
    let (es, ma) = (case.mesh.element_size, case.mesh.min_angle);
    parts
        .par_iter()
        .map(|p| mesh_polygon(&p.local, es * 2.0 * p.a, ma))
        .collect::<Vec<_>>()
        .into_iter()
        .enumerate()
        .map(|(i, r)| {
            r.map_err(|e| mesh_error(case, "mesh.element_size", &format!("particle {i}"), e))
        })
        .collect()
}

/// The generated container's walls: (name, cell id, polygons); a wall of several polygons is one
/// body of several pieces.
fn wall_polygons(s: &SampleSpec) -> Vec<(&'static str, i32, Vec<Vec<Vec2>>)> {
    let (w, h, t) = (s.width, s.height, s.wall_thickness);
    let rect = |x0: f64, y0: f64, x1: f64, y1: f64| vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1]];
    match s.container {
        Container::Box => vec![
            ("bottom", -1, vec![rect(-t, -t, w + t, 0.0)]),
            ("left", -2, vec![rect(-t, 0.0, 0.0, h)]),
            ("right", -3, vec![rect(w, 0.0, w + t, h)]),
            ("top", -4, vec![rect(-t, h, w + t, h + t)]),
        ],
        Container::ShearBox => {
            // docs/theory.md §10: the gap centred on mid-height; the upper side pieces reach
            // past the box by the largest shear displacement, so the moving lower half never
            // opens a hole beneath them
            let (lo, hi) = (0.5 * (h - s.shear_gap), 0.5 * (h + s.shear_gap));
            let tu = t + MAX_SHEAR_DISPLACEMENT_FRACTION * w;
            let lower = vec![
                [-t, -t],
                [w + t, -t],
                [w + t, lo],
                [w, lo],
                [w, 0.0],
                [0.0, 0.0],
                [0.0, lo],
                [-t, lo],
            ];
            vec![
                ("lower", -1, vec![lower]),
                (
                    "upper",
                    -2,
                    vec![
                        rect(-tu, hi, 0.0, h + 2.0 * t),
                        rect(w, hi, w + tu, h + 2.0 * t),
                    ],
                ),
                ("top", -4, vec![rect(0.0, h, w, h + t)]),
            ]
        }
    }
}

/// The area-weighted centroid of a wall's pieces.
fn pieces_centroid(pieces: &[Vec<Vec2>]) -> Vec2 {
    let (mut c, mut a) = ([0.0, 0.0], 0.0);
    for p in pieces {
        let (pc, pa) = (geom::centroid(p), geom::signed_area(p).abs());
        c = [c[0] + pa * pc[0], c[1] + pa * pc[1]];
        a += pa;
    }
    [c[0] / a, c[1] / a]
}

/// Meshes the pieces of one wall into one mesh (the pieces' nodes in order).
fn mesh_pieces(
    pieces: &[Vec<Vec2>],
    edge: f64,
    min_angle: f64,
) -> Result<TriMesh, crate::mesh::MeshError> {
    let mut out = TriMesh {
        nodes: Vec::new(),
        tris: Vec::new(),
    };
    for p in pieces {
        let m = mesh_polygon(p, edge, min_angle)?;
        let base = out.nodes.len() as u32;
        out.nodes.extend(m.nodes);
        out.tris.extend(m.tris.iter().map(|t| t.map(|n| n + base)));
    }
    Ok(out)
}

fn wall_id(name: &str) -> Option<i32> {
    WALLS
        .iter()
        .position(|w| *w == name)
        .map(|i| -(i as i32) - 1)
}

/// Builds the whole scene of a case.
pub fn build(case: &Case) -> Result<Scene, CaseError> {
    crate::sample::cost::check(case)?;
    let scene = build_unchecked(case)?;
    check_triangles(case, &scene)?;
    Ok(scene)
}

/// Every triangle of the scene, inflated and (particles) shrunken, must have a positive area as
/// the element computes it; the bounds of the case's keys make it so, and this makes sure no
/// case reaches the model with a flat or inverted triangle.
fn check_triangles(case: &Case, scene: &Scene) -> Result<(), CaseError> {
    for b in &scene.bodies {
        let flat = |nodes: &[Vec2]| {
            b.mesh.tris.iter().any(|t| {
                let xs = t.map(|i| nodes[i as usize]);
                crate::fem::element::reference(&xs).is_none()
            })
        };
        let shrunk_flat = b.shrunk.as_deref().is_some_and(flat);
        if flat(&b.mesh.nodes) || shrunk_flat {
            let key = match b.kind {
                BodyKind::Particle { .. } => "sample.shrink".to_string(),
                BodyKind::Wall if case.bodies.iter().all(|x| x.name != b.name) => {
                    "sample.wall_thickness".to_string()
                }
                _ => format!("body.{}.polygon", b.name),
            };
            return Err(case.source.error(
                &key,
                format!(
                    "body {} has a triangle too small to keep its shape in floating point at its position: give larger bodies, or a larger sample.shrink for particles",
                    b.name
                ),
            ));
        }
    }
    Ok(())
}

fn build_unchecked(case: &Case) -> Result<Scene, CaseError> {
    let mut scene = Scene::default();
    if let Some(s) = &case.sample {
        let (cls, parts) = draw(case, s);
        let omega = s.shrink;
        let radii: Vec<f64> = parts.iter().map(|p| p.a * omega).collect();
        let tree = SeedTree::new(case.run.seed);
        // keep each centre its inflated radius (≈ a, as λω ≈ 1) from the walls: inflation never
        // pushes a particle into a wall
        let margins: Vec<f64> = parts.iter().map(|p| p.a).collect();
        let centres = placement::place_with_margins(&radii, &margins, s.width, s.height, s.max_trials, &tree).map_err(|f| {
            let p = &parts[f.index];
            let c = &cls[p.class as usize];
            case.source.error(
                "sample.shrink",
                format!(
                    "could not place particle {} (class d = [{}, {}] m, shrunken radius {:.4} m) after {} trials; use a smaller sample.shrink, a larger sample.box or a larger sample.max_trials",
                    f.index, c.d_min, c.d_max, radii[f.index], f.trials
                ),
            )
        })?;
        let meshes = mesh_particles(case, &parts)?;
        // eq. 14: porosity of the shrunken sample; eq. 20: the inflation factor
        let shrunk_area: f64 = parts.iter().map(|p| p.area * omega * omega).sum();
        let box_area = s.width * s.height;
        let n0 = inflate::porosity(shrunk_area, box_area);
        let lambda = inflate::inflation_factor(s.porosity, n0);
        let mut class_area = vec![0.0; cls.len()];
        let mut class_count = vec![0usize; cls.len()];
        let mut solid = 0.0;
        for (i, (p, m)) in parts.iter().zip(meshes).enumerate() {
            let c = centres[i];
            let shrunk: Vec<Vec2> = m
                .nodes
                .iter()
                .map(|q| [c[0] + omega * q[0], c[1] + omega * q[1]])
                .collect();
            let mut inflated = shrunk.clone();
            inflate::scale_about(&mut inflated, c, lambda); // eq. 21
            let mesh = TriMesh {
                nodes: inflated,
                tris: m.tris,
            };
            let a = mesh.area();
            solid += a;
            class_area[p.class as usize] += a;
            class_count[p.class as usize] += 1;
            scene.bodies.push(SceneBody {
                name: format!("p{i}"),
                id: i as i32,
                kind: BodyKind::Particle { class: p.class },
                material: s.material,
                motion: Motion::Free,
                velocity: [0.0, 0.0],
                centre: c,
                mesh,
                shrunk: Some(shrunk),
            });
        }
        scene.sample = Some(SampleReport {
            porosity_target: s.porosity,
            porosity_achieved: 1.0 - solid / box_area,
            n0,
            lambda,
            omega,
            classes: cls
                .iter()
                .enumerate()
                .map(|(i, c)| ClassReport {
                    d: [c.d_min, c.d_max],
                    fraction_target: c.fraction,
                    fraction_achieved: if solid > 0.0 {
                        class_area[i] / solid
                    } else {
                        0.0
                    },
                    count: class_count[i],
                })
                .collect(),
            particles: parts.len(),
        });
        if s.walls {
            // wall triangles about twice the finest particle elements (and no larger than the wall
            // is thick), so that a wall is as stiff in contact as the particles pressed on it
            let d_min = parts
                .iter()
                .map(|p| 2.0 * p.a)
                .fold(f64::INFINITY, f64::min);
            let wall_edge = s.wall_thickness.min(2.0 * case.mesh.element_size * d_min);
            for (name, id, pieces) in wall_polygons(s) {
                let mesh = mesh_pieces(&pieces, wall_edge, case.mesh.min_angle).map_err(|e| {
                    mesh_error(case, "sample.wall_thickness", &format!("wall {name}"), e)
                })?;
                scene.bodies.push(SceneBody {
                    name: name.to_string(),
                    id,
                    kind: BodyKind::Wall,
                    material: s.material,
                    motion: Motion::Fixed,
                    velocity: [0.0, 0.0],
                    centre: pieces_centroid(&pieces),
                    mesh,
                    shrunk: None,
                });
            }
        }
    }
    let first_body_id = scene.sample.as_ref().map_or(0, |s| s.particles) as i32;
    for (j, b) in case.bodies.iter().enumerate() {
        scene
            .bodies
            .push(build_body(case, b, first_body_id + j as i32)?);
    }
    Ok(scene)
}

fn build_body(case: &Case, b: &BodySpec, id: i32) -> Result<SceneBody, CaseError> {
    let size = b
        .element_size
        .unwrap_or(case.mesh.element_size * diameter(&b.polygon));
    let mesh = mesh_polygon(&b.polygon, size, case.mesh.min_angle).map_err(|e| {
        mesh_error(
            case,
            &format!("body.{}.polygon", b.name),
            &format!("body {}", b.name),
            e,
        )
    })?;
    let wall = wall_id(&b.name);
    Ok(SceneBody {
        name: b.name.clone(),
        id: wall.unwrap_or(id),
        kind: if wall.is_some() {
            BodyKind::Wall
        } else {
            BodyKind::Body
        },
        material: b.material,
        motion: b.motion,
        velocity: b.velocity,
        centre: geom::centroid(&b.polygon),
        mesh,
        shrunk: None,
    })
}
