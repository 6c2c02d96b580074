//! `[[body]]`: explicit bodies, their names, materials, polygons and motions.

use super::check::{material_index, motion, Check};
use super::R;
use crate::case::defaults as D;
use crate::case::raw::RawBody;
use crate::case::{BodySpec, Material, Motion, SampleSpec};
use crate::geom;

pub(super) fn validate_bodies(
    c: &Check,
    raw: Vec<RawBody>,
    sample: Option<&SampleSpec>,
    materials: &[Material],
) -> R<Vec<BodySpec>> {
    let mut bodies: Vec<BodySpec> = Vec::new();
    for (i, b) in raw.into_iter().enumerate() {
        let body = validate_body(c, i, b, &bodies, sample, materials)?;
        bodies.push(body);
    }
    Ok(bodies)
}

fn validate_body(
    c: &Check,
    i: usize,
    b: RawBody,
    prev: &[BodySpec],
    sample: Option<&SampleSpec>,
    materials: &[Material],
) -> R<BodySpec> {
    let base = match &b.name {
        Some(n) => format!("body.{n}"),
        None => format!("body[{i}]"),
    };
    let k = |f: &str| format!("{base}.{f}");
    let name = b.name.clone().unwrap_or_else(|| format!("body{i}"));
    if name.is_empty() {
        return Err(c.err(&k("name"), "must not be empty"));
    }
    if prev.iter().any(|o| o.name == name) {
        return Err(c.err(
            &k("name"),
            format!("two bodies are named \"{name}\"; names must be unique"),
        ));
    }
    if let Some(s) = sample {
        if s.wall_names().contains(&name.as_str()) {
            return Err(c.err(&k("name"), format!("\"{name}\" is a container wall of [sample]; set sample.walls = false to give your own walls")));
        }
        // the sample's particles are p0, p1, … (bodies.csv, body_history, the frames' body ids)
        if name
            .strip_prefix('p')
            .is_some_and(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit()))
        {
            return Err(c.err(&k("name"), format!("\"{name}\" is the name of a particle of [sample] (p0, p1, …): give the body another name")));
        }
    }
    let mat_name = b.material.clone().unwrap_or_else(|| D::MATERIAL.into());
    let material = material_index(c, &k("material"), &mat_name, materials)?;
    let pts = b
        .polygon
        .ok_or_else(|| c.err(&base, "a body needs a polygon = [[x, y], ...]"))?;
    let polygon = body_polygon(c, &k("polygon"), &pts)?;
    let velocity = match &b.velocity {
        Some(v) => c.pair(&k("velocity"), v)?,
        None => D::BODY_VELOCITY,
    };
    let motion = match &b.motion {
        Some(v) => motion(c, &k("motion"), v)?,
        None => Motion::Free,
    };
    if motion != Motion::Free && velocity != [0.0, 0.0] {
        return Err(c.err(
            &k("velocity"),
            "is the initial velocity of a free body; this body's motion is prescribed (give the \
             velocity in its motion, motion = { velocity = [vx, vy] }, or make it free)",
        ));
    }
    let element_size = match b.element_size {
        Some(e) => Some(c.positive(&k("element_size"), e, "element size (m)")?),
        None => None,
    };
    Ok(BodySpec {
        name,
        material,
        polygon,
        velocity,
        motion,
        element_size,
    })
}

/// A simple polygon of at least 3 vertices, made counter-clockwise.
fn body_polygon(c: &Check, key: &str, pts: &[Vec<f64>]) -> R<Vec<geom::Vec2>> {
    let mut polygon = Vec::with_capacity(pts.len());
    for p in pts {
        polygon.push(c.pair(key, p)?);
    }
    if polygon
        .iter()
        .any(|p| p[0].abs().max(p[1].abs()) > D::MAX_LENGTH)
    {
        return Err(c.err(
            key,
            format!("coordinates must be at most {:.0e} m in magnitude (fdem's limit on lengths, docs/case-format.md)", D::MAX_LENGTH),
        ));
    }
    if polygon.len() < 3 {
        return Err(c.err(key, "a polygon needs at least 3 vertices"));
    }
    if let Some((ea, eb)) = geom::self_intersection(&polygon) {
        return Err(c.err(key, format!("the polygon intersects itself (edges {ea} and {eb}, counting from 0); give a simple polygon")));
    }
    let area = geom::signed_area(&polygon);
    if area.abs() <= 0.0 {
        return Err(c.err(key, "the polygon has zero area"));
    }
    if area < 0.0 {
        polygon.reverse();
    }
    Ok(polygon)
}
