//! `[sample]`: the box, porosity, shape parameters, placement and the grading (classes or a
//! curve).

use super::check::{material_index, Check};
use super::R;
use crate::case::defaults as D;
use crate::case::raw::{RawClass, RawCurve, RawSample};
use crate::case::{Container, GradingClass, Material, MeshSpec, SampleSpec};

pub(super) fn validate_sample(c: &Check, s: RawSample, materials: &[Material]) -> R<SampleSpec> {
    let mat_name = s.material.clone().unwrap_or_else(|| D::MATERIAL.into());
    let material = material_index(c, "sample.material", &mat_name, materials)?;
    let b = s
        .box_
        .ok_or_else(|| c.err("sample", "missing key box = [width, height] (m)"))?;
    let [width, height] = c.pair("sample.box", &b)?;
    if width <= 0.0 || height <= 0.0 {
        return Err(c.err("sample.box", "width and height must be > 0"));
    }
    if width.max(height) > D::MAX_LENGTH {
        return Err(c.err(
            "sample.box",
            format!("width and height must be at most {:.0e} m (fdem's limit on lengths, docs/case-format.md)", D::MAX_LENGTH),
        ));
    }
    let porosity = c.range(
        "sample.porosity",
        s.porosity
            .ok_or_else(|| c.err("sample", "missing key porosity"))?,
        0.0,
        1.0,
        true,
        false,
        "porosity",
    )?;
    let sides = s.sides.unwrap_or_else(|| D::SIDES.to_vec());
    if sides.len() != 2 || sides[0] < 3 || sides[1] < sides[0] || sides[1] > 64 {
        return Err(c.err(
            "sample.sides",
            "must be [min, max] with 3 <= min <= max <= 64",
        ));
    }
    let grading = grading(c, s.grading, s.grading_curve)?;
    let d_min_cut = c.non_negative(
        "sample.d_min_cut",
        s.d_min_cut.unwrap_or(D::D_MIN_CUT),
        "d_min_cut (m)",
    )?;
    let dmax = grading.iter().map(|g| g.d[1]).fold(0.0, f64::max);
    if d_min_cut >= dmax {
        return Err(c.err(
            "sample.d_min_cut",
            format!("cuts every class (largest diameter {dmax} m)"),
        ));
    }
    if dmax >= width.min(height) {
        return Err(c.err(
            "sample.box",
            format!("the largest particle ({dmax} m) does not fit the box"),
        ));
    }
    let container = container(c, s.container.as_deref())?;
    let shear_gap = shear_gap(c, s.shear_gap, container, &grading, d_min_cut)?;
    Ok(SampleSpec {
        material,
        width,
        height,
        porosity,
        sides: (sides[0] as u32, sides[1] as u32),
        min_ellipticity: c.range(
            "sample.min_ellipticity",
            s.min_ellipticity.unwrap_or(D::MIN_ELLIPTICITY),
            0.0,
            1.0,
            false,
            true,
            "minimum ellipticity b/a",
        )?,
        angle_jitter: c.range(
            "sample.angle_jitter",
            s.angle_jitter.unwrap_or(D::ANGLE_JITTER),
            0.0,
            1.0,
            true,
            false,
            "angle jitter δ",
        )?,
        shrink: c.range(
            "sample.shrink",
            s.shrink.unwrap_or(D::SHRINK),
            0.0,
            1.0,
            false,
            false,
            "shrink factor ω",
        )?,
        max_trials: max_trials(c, s.max_trials.unwrap_or(D::MAX_TRIALS))?,
        grading,
        d_min_cut,
        wall_thickness: wall_thickness(c, s.wall_thickness.unwrap_or(D::WALL_THICKNESS))?,
        walls: s.walls.unwrap_or(D::WALLS),
        container,
        shear_gap,
    })
}

/// `sample.container`: `"box"` or `"shear_box"`.
fn container(c: &Check, raw: Option<&str>) -> R<Container> {
    match raw.unwrap_or(D::CONTAINER) {
        "box" => Ok(Container::Box),
        "shear_box" => Ok(Container::ShearBox),
        other => Err(c.err(
            "sample.container",
            format!("unknown container \"{other}\"; allowed: \"box\", \"shear_box\""),
        )),
    }
}

/// `sample.shear_gap` of a shear box: in [0, d_min), so that no particle passes the gap;
/// default [`D::SHEAR_GAP_FRACTION`] × d_min (the smallest diameter after `d_min_cut`).
fn shear_gap(
    c: &Check,
    raw: Option<f64>,
    container: Container,
    grading: &[GradingClass],
    d_min_cut: f64,
) -> R<f64> {
    let d_min = grading
        .iter()
        .map(|g| g.d[0].max(d_min_cut))
        .fold(f64::INFINITY, f64::min);
    match (raw, container) {
        (None, _) => Ok(D::SHEAR_GAP_FRACTION * d_min),
        (Some(_), Container::Box) => Err(c.err(
            "sample.shear_gap",
            "the gap between the halves of a shear box: only with sample.container = \"shear_box\"",
        )),
        (Some(g), Container::ShearBox) => {
            c.finite("sample.shear_gap", g)?;
            if g < 0.0 || g >= d_min {
                return Err(c.err(
                    "sample.shear_gap",
                    format!("{g} m: must be in [0, {d_min}) m, below the smallest particle diameter, so that no particle passes the gap"),
                ));
            }
            Ok(g)
        }
    }
}

fn max_trials(c: &Check, v: u64) -> R<u64> {
    let v = c.at_least("sample.max_trials", v, 1, "max_trials")?;
    if v > D::MAX_TRIALS_LIMIT {
        return Err(c.err(
            "sample.max_trials",
            format!(
                "max_trials must be at most {} (fdem's limit, docs/case-format.md)",
                D::MAX_TRIALS_LIMIT
            ),
        ));
    }
    Ok(v)
}

fn wall_thickness(c: &Check, v: f64) -> R<f64> {
    let v = c.positive("sample.wall_thickness", v, "wall thickness (m)")?;
    if v > D::MAX_LENGTH {
        return Err(c.err(
            "sample.wall_thickness",
            format!("wall thickness must be at most {:.0e} m (fdem's limit on lengths, docs/case-format.md)", D::MAX_LENGTH),
        ));
    }
    Ok(v)
}

/// The shrunken particles' elements must stay large against the rounding of their node
/// coordinates (about 1e-16 × the box's size): `shrink × element_size × d_min` at least
/// [`D::MIN_SHRUNK_EDGE_RATIO`] × the box's larger side.
pub(super) fn check_shrink(c: &Check, s: &SampleSpec, mesh: &MeshSpec) -> R<()> {
    let d_min = s
        .grading
        .iter()
        .map(|g| g.d[0].max(s.d_min_cut))
        .fold(f64::INFINITY, f64::min);
    let edge = s.shrink * mesh.element_size * d_min;
    let side = s.width.max(s.height);
    if edge < D::MIN_SHRUNK_EDGE_RATIO * side {
        return Err(c.err(
            "sample.shrink",
            format!(
                "the shrunken particles' elements (shrink × mesh.element_size × smallest diameter = {edge:.3e} m) must be at least {:.0e} × the box's larger side ({side} m), or rounding flattens them; use a larger sample.shrink",
                D::MIN_SHRUNK_EDGE_RATIO
            ),
        ));
    }
    Ok(())
}

/// Exactly one of `grading` (classes) and `grading_curve`.
fn grading(
    c: &Check,
    classes: Option<Vec<RawClass>>,
    curve: Option<RawCurve>,
) -> R<Vec<GradingClass>> {
    match (classes, curve) {
        (Some(_), Some(_)) => Err(c.err("sample.grading_curve", "give either grading (classes) or grading_curve, not both")),
        (None, None) => Err(c.err("sample", "missing grading: give grading = [{ d = [dmin, dmax], fraction = f }, ...] or grading_curve")),
        (Some(classes), None) => grading_classes(c, &classes),
        (None, Some(curve)) => grading_curve(c, &curve),
    }
}

/// Classes `{ d = [dmin, dmax], fraction = f }`: bounds ascending, fractions summing to 1, no
/// two classes overlapping.
fn grading_classes(c: &Check, classes: &[RawClass]) -> R<Vec<GradingClass>> {
    if classes.is_empty() {
        return Err(c.err("sample.grading", "needs at least one class"));
    }
    let mut out = Vec::new();
    let mut sum = 0.0;
    for (i, cl) in classes.iter().enumerate() {
        let kd = format!("sample.grading[{i}].d");
        let [d0, d1] = c.pair(&kd, &cl.d)?;
        if !(d0 > 0.0 && d1 > d0) {
            return Err(c.err(
                &kd,
                "class bounds must be [d_min, d_max] with 0 < d_min < d_max (m)",
            ));
        }
        let f = c.range(
            &format!("sample.grading[{i}].fraction"),
            cl.fraction,
            0.0,
            1.0,
            false,
            true,
            "fraction",
        )?;
        sum += f;
        out.push(GradingClass {
            d: [d0, d1],
            fraction: f,
        });
    }
    if (sum - 1.0).abs() > 1e-6 {
        return Err(c.err(
            "sample.grading",
            format!("fractions sum to {sum}; they must sum to 1"),
        ));
    }
    for i in 0..out.len() {
        for j in (i + 1)..out.len() {
            let (a, b) = (&out[i].d, &out[j].d);
            if a[0] < b[1] && b[0] < a[1] {
                return Err(c.err(
                    &format!("sample.grading[{j}].d"),
                    format!("class overlaps class {i} [{}, {}]", a[0], a[1]),
                ));
            }
        }
    }
    Ok(out)
}

/// A curve of sieve diameters and percent passing → classes, coarsest first.
fn grading_curve(c: &Check, curve: &RawCurve) -> R<Vec<GradingClass>> {
    let (d, p) = (&curve.d, &curve.passing);
    if d.len() < 2 || d.len() != p.len() {
        return Err(c.err(
            "sample.grading_curve",
            "d and passing must have the same length, at least 2",
        ));
    }
    if d.iter().any(|x| !(x.is_finite() && *x > 0.0)) || d.windows(2).any(|w| w[1] <= w[0]) {
        return Err(c.err(
            "sample.grading_curve.d",
            "sieve diameters must be positive and strictly ascending (m)",
        ));
    }
    if p.iter()
        .any(|x| !(x.is_finite() && (0.0..=100.0).contains(x)))
        || p.windows(2).any(|w| w[1] < w[0])
    {
        return Err(c.err(
            "sample.grading_curve.passing",
            "percent passing must be ascending, in [0, 100]",
        ));
    }
    if (p[p.len() - 1] - 100.0).abs() > 1e-9 {
        return Err(c.err(
            "sample.grading_curve.passing",
            "the last value must be 100 (percent passing the largest sieve)",
        ));
    }
    let mut out: Vec<GradingClass> = (1..d.len())
        .filter(|&i| p[i] > p[i - 1])
        .map(|i| GradingClass {
            d: [d[i - 1], d[i]],
            fraction: (p[i] - p[i - 1]) / (100.0 - p[0]),
        })
        .collect();
    if out.is_empty() {
        return Err(c.err("sample.grading_curve.passing", "no class has any material"));
    }
    out.reverse();
    Ok(out)
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    /// The paper case with its `grading_curve` replaced by `curve`.
    fn with_curve(curve: &str) -> Result<crate::case::Case, crate::error::CaseError> {
        let path =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/paper_confined_compression.toml");
        let text = std::fs::read_to_string(path).unwrap();
        let line = text
            .lines()
            .find(|l| l.starts_with("grading_curve"))
            .expect("the paper case gives a grading curve");
        crate::case::from_text("paper.toml", &text.replace(line, curve))
    }

    /// Between consecutive sieves lies a class with the difference of the percent passing; the
    /// part passing the finest sieve goes to the classes in proportion; empty classes are dropped;
    /// coarsest first.
    #[test]
    fn curve_gives_classes_coarsest_first_without_empty_ones() {
        let curve = "grading_curve = { d = [0.005, 0.01, 0.02, 0.04, 0.06], passing = [20, 28, 28, 68, 100] }";
        let case = with_curve(curve).expect("a valid curve");
        let g: Vec<([f64; 2], f64)> = case
            .sample
            .unwrap()
            .grading
            .iter()
            .map(|c| (c.d, c.fraction))
            .collect();
        let want = [
            ([0.04, 0.06], 0.4),
            ([0.02, 0.04], 0.5),
            ([0.005, 0.01], 0.1),
        ];
        assert_eq!(g.len(), want.len(), "{g:?}");
        for ((d, f), (wd, wf)) in g.iter().zip(want) {
            assert_eq!(*d, wd);
            assert!((f - wf).abs() < 1e-12, "{g:?}");
        }
    }

    #[test]
    fn curve_with_nothing_between_its_sieves_is_refused() {
        let e =
            with_curve("grading_curve = { d = [0.01, 0.02], passing = [100, 100] }").unwrap_err();
        assert_eq!(
            e.key.as_deref(),
            Some("sample.grading_curve.passing"),
            "{e}"
        );
    }
}
