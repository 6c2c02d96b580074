//! Raw case → [`Case`]: defaults, units (degrees → radians), resolved paths, and every range
//! check. This is the only place that rejects input; each rejection names the key and says what
//! is allowed.

use super::raw::*;
use super::*;
use crate::error::CaseError;
use crate::geom;

/// Default selective mass scaling of the settle and relax stages (a quantile of the triangles'
/// time-step limits; see [`crate::solver::inertia`]).
pub const DEFAULT_PACKING_SELECTIVE: f64 = 0.05;

type R<T> = Result<T, CaseError>;

/// Range checks that produce uniform messages.
struct Check<'a> {
    src: &'a Source,
}

impl Check<'_> {
    fn err(&self, key: &str, msg: impl Into<String>) -> CaseError {
        self.src.error(key, msg)
    }
    fn finite(&self, key: &str, v: f64) -> R<f64> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(key, "must be a finite number"))
        }
    }
    fn positive(&self, key: &str, v: f64, what: &str) -> R<f64> {
        if self.finite(key, v)? > 0.0 {
            Ok(v)
        } else {
            Err(self.err(key, format!("{what} must be > 0")))
        }
    }
    fn non_negative(&self, key: &str, v: f64, what: &str) -> R<f64> {
        if self.finite(key, v)? >= 0.0 {
            Ok(v)
        } else {
            Err(self.err(key, format!("{what} must be >= 0")))
        }
    }
    /// `lo <= v < hi` (closed = false: `lo < v < hi`).
    fn range(
        &self,
        key: &str,
        v: f64,
        lo: f64,
        hi: f64,
        lo_closed: bool,
        hi_closed: bool,
        what: &str,
    ) -> R<f64> {
        self.finite(key, v)?;
        let ok_lo = if lo_closed { v >= lo } else { v > lo };
        let ok_hi = if hi_closed { v <= hi } else { v < hi };
        if ok_lo && ok_hi {
            Ok(v)
        } else {
            let l = if lo_closed { '[' } else { '(' };
            let h = if hi_closed { ']' } else { ')' };
            Err(self.err(key, format!("{what} must be in {l}{lo}, {hi}{h}")))
        }
    }
    fn pair(&self, key: &str, v: &[f64]) -> R<Vec2> {
        if v.len() != 2 {
            return Err(self.err(key, format!("expected 2 numbers [x, y], got {}", v.len())));
        }
        Ok([self.finite(key, v[0])?, self.finite(key, v[1])?])
    }
    fn at_least(&self, key: &str, v: u64, lo: u64, what: &str) -> R<u64> {
        if v >= lo {
            Ok(v)
        } else {
            Err(self.err(key, format!("{what} must be >= {lo}")))
        }
    }
}

fn material_index(c: &Check, key: &str, name: &str, materials: &[Material]) -> R<usize> {
    materials
        .iter()
        .position(|m| m.name == name)
        .ok_or_else(|| {
            let known: Vec<_> = materials
                .iter()
                .map(|m| format!("\"{}\"", m.name))
                .collect();
            c.err(
                key,
                if known.is_empty() {
                    format!(
                        "unknown material \"{name}\": the case defines no [materials.NAME] section"
                    )
                } else {
                    format!("unknown material \"{name}\"; defined: {}", known.join(", "))
                },
            )
        })
}

fn motion(c: &Check, key: &str, v: &toml::Value) -> R<Motion> {
    const ALLOWED: &str = "allowed: \"free\", \"fixed\" or { velocity = [vx, vy] }";
    match v {
        toml::Value::String(s) if s == "free" => Ok(Motion::Free),
        toml::Value::String(s) if s == "fixed" => Ok(Motion::Fixed),
        toml::Value::Table(t) if t.len() == 1 && t.contains_key("velocity") => {
            let arr = t["velocity"].as_array().map(|a| {
                a.iter()
                    .map(|x| x.as_float().or(x.as_integer().map(|i| i as f64)))
                    .collect::<Option<Vec<f64>>>()
            });
            match arr {
                Some(Some(a)) => Ok(Motion::Velocity(c.pair(key, &a)?)),
                _ => Err(c.err(key, format!("velocity must be [vx, vy] in m/s; {ALLOWED}"))),
            }
        }
        _ => Err(c.err(key, format!("unknown motion; {ALLOWED}"))),
    }
}

/// Validates the raw case.
pub fn validate(src: Source, raw: RawCase) -> R<Case> {
    let c = Check { src: &src };
    let case_dir = src.file.parent().map(Path::to_path_buf).unwrap_or_default();

    // [run]
    let rr = raw.run.unwrap_or_default();
    let name = match rr.name {
        Some(n) => {
            if n.is_empty() || n.contains(['/', '\\']) || n.chars().any(char::is_control) {
                return Err(c.err(
                    "run.name",
                    "must be a non-empty name without slashes (it is used in file names)",
                ));
            }
            n
        }
        None => src
            .file
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "case".into()),
    };
    let output = case_dir.join(rr.output.unwrap_or_else(|| format!("out/{name}")));
    let run = RunSpec {
        name,
        seed: rr.seed.unwrap_or(1),
        output,
        threads: rr.threads.unwrap_or(0) as usize,
    };

    // [materials.NAME]
    let mut materials = Vec::new();
    for (mname, m) in raw.materials.unwrap_or_default() {
        let k = |f: &str| format!("materials.{mname}.{f}");
        materials.push(Material {
            density: c.positive(&k("density"), m.density.unwrap_or(2180.0), "density")?,
            young: c.positive(&k("young"), m.young.unwrap_or(20e9), "Young's modulus")?,
            poisson: c.range(
                &k("poisson"),
                m.poisson.unwrap_or(0.2),
                -1.0,
                0.5,
                false,
                false,
                "Poisson's ratio",
            )?,
            damping: c.non_negative(&k("damping"), m.damping.unwrap_or(4078.0), "damping")?,
            name: mname,
        });
    }

    // [contact]
    let rc = raw.contact.unwrap_or_default();
    let contact = ContactSpec {
        friction_angle: c
            .range(
                "contact.friction_angle",
                rc.friction_angle.unwrap_or(45.0),
                0.0,
                90.0,
                true,
                false,
                "friction angle (degrees)",
            )?
            .to_radians(),
        normal_penalty: c.positive(
            "contact.normal_penalty",
            rc.normal_penalty.unwrap_or(20e9),
            "normal penalty",
        )?,
        tangential_penalty: c.non_negative(
            "contact.tangential_penalty",
            rc.tangential_penalty.unwrap_or(10e9),
            "tangential penalty",
        )?,
    };

    // [mesh]
    let rm = raw.mesh.unwrap_or_default();
    let mesh = MeshSpec {
        element_size: c.range(
            "mesh.element_size",
            rm.element_size.unwrap_or(0.25),
            0.0,
            1.0,
            false,
            true,
            "element size (fraction of a particle's diameter)",
        )?,
        min_angle: c.range(
            "mesh.min_angle",
            rm.min_angle.unwrap_or(25.0),
            0.0,
            30.0,
            false,
            true,
            "minimum angle (degrees; the mesher guarantees up to 30)",
        )?,
    };

    // [sample]
    let sample = match raw.sample {
        None => None,
        Some(s) => Some(validate_sample(&c, s, &materials)?),
    };

    // [[body]]
    let mut bodies: Vec<BodySpec> = Vec::new();
    for (i, b) in raw.body.unwrap_or_default().into_iter().enumerate() {
        let base = match &b.name {
            Some(n) => format!("body.{n}"),
            None => format!("body[{i}]"),
        };
        let k = |f: &str| format!("{base}.{f}");
        let name = b.name.clone().unwrap_or_else(|| format!("body{i}"));
        if name.is_empty() {
            return Err(c.err(&k("name"), "must not be empty"));
        }
        if bodies.iter().any(|o| o.name == name) {
            return Err(c.err(
                &k("name"),
                format!("two bodies are named \"{name}\"; names must be unique"),
            ));
        }
        if let Some(s) = &sample {
            if s.walls && WALLS.contains(&name.as_str()) {
                return Err(c.err(&k("name"), format!("\"{name}\" is a container wall of [sample]; set sample.walls = false to give your own walls")));
            }
        }
        let mat_name = b.material.clone().unwrap_or_else(|| "rock".into());
        let material = material_index(&c, &k("material"), &mat_name, &materials)?;
        let pts = b
            .polygon
            .ok_or_else(|| c.err(&base, "a body needs a polygon = [[x, y], ...]"))?;
        let mut polygon = Vec::with_capacity(pts.len());
        for p in &pts {
            polygon.push(c.pair(&k("polygon"), p)?);
        }
        if polygon.len() < 3 {
            return Err(c.err(&k("polygon"), "a polygon needs at least 3 vertices"));
        }
        if let Some((ea, eb)) = geom::self_intersection(&polygon) {
            return Err(c.err(&k("polygon"), format!("the polygon intersects itself (edges {ea} and {eb}, counting from 0); give a simple polygon")));
        }
        let area = geom::signed_area(&polygon);
        if area.abs() <= 0.0 {
            return Err(c.err(&k("polygon"), "the polygon has zero area"));
        }
        if area < 0.0 {
            polygon.reverse();
        }
        let velocity = match &b.velocity {
            Some(v) => c.pair(&k("velocity"), v)?,
            None => [0.0, 0.0],
        };
        let motion = match &b.motion {
            Some(v) => motion(&c, &k("motion"), v)?,
            None => Motion::Free,
        };
        let element_size = match b.element_size {
            Some(e) => Some(c.positive(&k("element_size"), e, "element size (m)")?),
            None => None,
        };
        bodies.push(BodySpec {
            name,
            material,
            polygon,
            velocity,
            motion,
            element_size,
        });
    }
    if sample.is_none() && bodies.is_empty() {
        return Err(CaseError {
            file: Some(src.file.clone()),
            ..CaseError::new("the case has no [sample] and no [[body]]: nothing to simulate")
        });
    }

    // [fracture]
    let fracture = match raw.fracture {
        None => None,
        Some(f) => {
            let max_e = materials.iter().map(|m| m.young).fold(0.0, f64::max);
            Some(FractureSpec {
                tensile_strength: c.positive(
                    "fracture.tensile_strength",
                    f.tensile_strength.unwrap_or(5e6),
                    "tensile strength",
                )?,
                cohesion: c.positive(
                    "fracture.cohesion",
                    f.cohesion.unwrap_or(20e6),
                    "cohesion",
                )?,
                internal_friction_angle: c
                    .range(
                        "fracture.internal_friction_angle",
                        f.internal_friction_angle.unwrap_or(30.0),
                        0.0,
                        90.0,
                        true,
                        false,
                        "internal friction angle (degrees)",
                    )?
                    .to_radians(),
                fracture_energy_i: c.positive(
                    "fracture.fracture_energy_i",
                    f.fracture_energy_i.unwrap_or(10.0),
                    "mode I fracture energy",
                )?,
                fracture_energy_ii: c.positive(
                    "fracture.fracture_energy_ii",
                    f.fracture_energy_ii.unwrap_or(50.0),
                    "mode II fracture energy",
                )?,
                joint_penalty: c.positive(
                    "fracture.joint_penalty",
                    f.joint_penalty.unwrap_or(10.0 * max_e.max(1.0)),
                    "joint penalty",
                )?,
            })
        }
    };

    // [solver]
    let rs = raw.solver.unwrap_or_default();
    let time_step = match &rs.time_step {
        None => TimeStep::Auto,
        Some(toml::Value::String(s)) if s == "auto" => TimeStep::Auto,
        Some(toml::Value::Float(f)) => {
            TimeStep::Fixed(c.positive("solver.time_step", *f, "time step (s)")?)
        }
        Some(toml::Value::Integer(i)) => {
            TimeStep::Fixed(c.positive("solver.time_step", *i as f64, "time step (s)")?)
        }
        Some(_) => {
            return Err(c.err(
                "solver.time_step",
                "must be \"auto\" or a time step in seconds",
            ))
        }
    };
    let solver = SolverSpec {
        time_step,
        safety: c.range(
            "solver.safety",
            rs.safety.unwrap_or(0.2),
            0.0,
            1.0,
            false,
            true,
            "safety factor",
        )?,
        check_every: c.at_least(
            "solver.check_every",
            rs.check_every.unwrap_or(1000),
            1,
            "check_every",
        )?,
    };

    let body_names: Vec<String> = sample
        .iter()
        .filter(|s| s.walls)
        .flat_map(|_| WALLS.iter().map(|w| w.to_string()))
        .chain(bodies.iter().map(|b| b.name.clone()))
        .collect();

    // [[stage]]
    let mut stages: Vec<Stage> = Vec::new();
    for (i, s) in raw.stage.unwrap_or_default().into_iter().enumerate() {
        stages.push(validate_stage(&c, i, s, &stages, &body_names, &solver)?);
    }

    // [output]
    let ro = raw.output.unwrap_or_default();
    let fields = ro.fields.unwrap_or_else(|| {
        // `broken` only means something with [fracture]: then it is in the default set
        let n = if fracture.is_some() { 6 } else { 5 };
        FIELDS[..n].iter().map(|s| s.to_string()).collect()
    });
    for f in &fields {
        if !FIELDS.contains(&f.as_str()) {
            return Err(c.err(
                "output.fields",
                format!("unknown field \"{f}\"; allowed: {}", FIELDS.join(", ")),
            ));
        }
    }
    let body_history = ro.body_history.unwrap_or_default();
    let is_particle = |b: &str| {
        sample.is_some()
            && b.len() > 1
            && b.starts_with('p')
            && b[1..].bytes().all(|c| c.is_ascii_digit())
    };
    for b in &body_history {
        if !body_names.contains(b) && !is_particle(b) {
            return Err(c.err(
                "output.body_history",
                format!(
                    "no body is named \"{b}\"; bodies: {}",
                    body_names.join(", ")
                ),
            ));
        }
    }
    let output = OutputSpec {
        frame_every: c.non_negative(
            "output.frame_every",
            ro.frame_every.unwrap_or(0.002),
            "frame interval (s)",
        )?,
        fields,
        body_history,
        energy_every: ro.energy_every.unwrap_or(1000),
        checkpoint_every: ro.checkpoint_every.unwrap_or(0),
    };

    Ok(Case {
        source: src,
        run,
        materials,
        contact,
        sample,
        mesh,
        bodies,
        fracture,
        solver,
        stages,
        output,
    })
}

fn validate_sample(c: &Check, s: RawSample, materials: &[Material]) -> R<SampleSpec> {
    let mat_name = s.material.clone().unwrap_or_else(|| "rock".into());
    let material = material_index(c, "sample.material", &mat_name, materials)?;
    let b = s
        .box_
        .ok_or_else(|| c.err("sample", "missing key box = [width, height] (m)"))?;
    let [width, height] = c.pair("sample.box", &b)?;
    if width <= 0.0 || height <= 0.0 {
        return Err(c.err("sample.box", "width and height must be > 0"));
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
    let sides = s.sides.unwrap_or_else(|| vec![5, 10]);
    if sides.len() != 2 || sides[0] < 3 || sides[1] < sides[0] || sides[1] > 64 {
        return Err(c.err(
            "sample.sides",
            "must be [min, max] with 3 <= min <= max <= 64",
        ));
    }
    let grading = match (s.grading, s.grading_curve) {
        (Some(_), Some(_)) => return Err(c.err("sample.grading_curve", "give either grading (classes) or grading_curve, not both")),
        (None, None) => return Err(c.err("sample", "missing grading: give grading = [{ d = [dmin, dmax], fraction = f }, ...] or grading_curve")),
        (Some(classes), None) => {
            if classes.is_empty() {
                return Err(c.err("sample.grading", "needs at least one class"));
            }
            let mut out = Vec::new();
            let mut sum = 0.0;
            for (i, cl) in classes.iter().enumerate() {
                let kd = format!("sample.grading[{i}].d");
                let [d0, d1] = c.pair(&kd, &cl.d)?;
                if !(d0 > 0.0 && d1 > d0) {
                    return Err(c.err(&kd, "class bounds must be [d_min, d_max] with 0 < d_min < d_max (m)"));
                }
                let f = c.range(&format!("sample.grading[{i}].fraction"), cl.fraction, 0.0, 1.0, false, true, "fraction")?;
                sum += f;
                out.push(GradingClass { d: [d0, d1], fraction: f });
            }
            if (sum - 1.0).abs() > 1e-6 {
                return Err(c.err("sample.grading", format!("fractions sum to {sum}; they must sum to 1")));
            }
            for i in 0..out.len() {
                for j in (i + 1)..out.len() {
                    let (a, b) = (&out[i].d, &out[j].d);
                    if a[0] < b[1] && b[0] < a[1] {
                        return Err(c.err(&format!("sample.grading[{j}].d"), format!("class overlaps class {i} [{}, {}]", a[0], a[1])));
                    }
                }
            }
            out
        }
        (None, Some(curve)) => {
            let (d, p) = (&curve.d, &curve.passing);
            if d.len() < 2 || d.len() != p.len() {
                return Err(c.err("sample.grading_curve", "d and passing must have the same length, at least 2"));
            }
            if d.iter().any(|x| !(x.is_finite() && *x > 0.0)) || d.windows(2).any(|w| w[1] <= w[0]) {
                return Err(c.err("sample.grading_curve.d", "sieve diameters must be positive and strictly ascending (m)"));
            }
            if p.iter().any(|x| !(x.is_finite() && (0.0..=100.0).contains(x))) || p.windows(2).any(|w| w[1] < w[0]) {
                return Err(c.err("sample.grading_curve.passing", "percent passing must be ascending, in [0, 100]"));
            }
            if (p[p.len() - 1] - 100.0).abs() > 1e-9 {
                return Err(c.err("sample.grading_curve.passing", "the last value must be 100 (percent passing the largest sieve)"));
            }
            let mut out: Vec<GradingClass> = (1..d.len())
                .filter(|&i| p[i] > p[i - 1])
                .map(|i| GradingClass { d: [d[i - 1], d[i]], fraction: (p[i] - p[i - 1]) / (100.0 - p[0]) })
                .collect();
            if out.is_empty() {
                return Err(c.err("sample.grading_curve.passing", "no class has any material"));
            }
            out.reverse();
            out
        }
    };
    let d_min_cut = c.non_negative(
        "sample.d_min_cut",
        s.d_min_cut.unwrap_or(0.0),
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
    Ok(SampleSpec {
        material,
        width,
        height,
        porosity,
        sides: (sides[0] as u32, sides[1] as u32),
        min_ellipticity: c.range(
            "sample.min_ellipticity",
            s.min_ellipticity.unwrap_or(0.5),
            0.0,
            1.0,
            false,
            true,
            "minimum ellipticity b/a",
        )?,
        angle_jitter: c.range(
            "sample.angle_jitter",
            s.angle_jitter.unwrap_or(0.5),
            0.0,
            1.0,
            true,
            false,
            "angle jitter δ",
        )?,
        shrink: c.range(
            "sample.shrink",
            s.shrink.unwrap_or(0.2),
            0.0,
            1.0,
            false,
            false,
            "shrink factor ω",
        )?,
        max_trials: c.at_least(
            "sample.max_trials",
            s.max_trials.unwrap_or(100_000),
            1,
            "max_trials",
        )?,
        grading,
        d_min_cut,
        wall_thickness: c.positive(
            "sample.wall_thickness",
            s.wall_thickness.unwrap_or(0.02),
            "wall thickness (m)",
        )?,
        walls: s.walls.unwrap_or(true),
    })
}

fn validate_stage(
    c: &Check,
    i: usize,
    s: RawStage,
    prev: &[Stage],
    bodies: &[String],
    solver: &SolverSpec,
) -> R<Stage> {
    let base = match &s.name {
        Some(n) => format!("stage.{n}"),
        None => format!("stage[{i}]"),
    };
    let k = |f: &str| format!("{base}.{f}");
    let kind_word = s.kind.clone().ok_or_else(|| {
        c.err(
            &base,
            "missing key kind; allowed: \"settle\", \"relax\", \"compress\", \"dynamic\"",
        )
    })?;
    let name = s.name.clone().unwrap_or_else(|| kind_word.clone());
    if prev.iter().any(|p| p.name == name) {
        return Err(c.err(
            &k("name"),
            format!("two stages are named \"{name}\"; names must be unique"),
        ));
    }
    // keys that only some kinds take
    let only = |present: bool, key: &str, kinds: &str| -> R<()> {
        if present {
            Err(c.err(
                &k(key),
                format!("{key} is not a key of a {kind_word} stage (it belongs to {kinds})"),
            ))
        } else {
            Ok(())
        }
    };
    let kind = match kind_word.as_str() {
        "settle" => {
            only(s.until_kinetic_ratio.is_some(), "until_kinetic_ratio", "relax stages")?;
            only(s.platen_velocity.is_some() || s.until_strain.is_some(), if s.platen_velocity.is_some() { "platen_velocity" } else { "until_strain" }, "compress stages")?;
            only(s.duration.is_some(), "duration", "dynamic stages")?;
            StageKind::Settle { until_max_overlap: c.range(&k("until_max_overlap"), s.until_max_overlap.unwrap_or(0.005), 0.0, 1.0, false, false, "until_max_overlap")? }
        }
        "relax" => {
            only(s.inflation_steps.is_some(), "inflation_steps", "settle stages")?;
            only(s.until_max_overlap.is_some(), "until_max_overlap", "settle stages")?;
            only(s.platen_velocity.is_some() || s.until_strain.is_some(), if s.platen_velocity.is_some() { "platen_velocity" } else { "until_strain" }, "compress stages")?;
            only(s.duration.is_some(), "duration", "dynamic stages")?;
            StageKind::Relax { until_kinetic_ratio: c.range(&k("until_kinetic_ratio"), s.until_kinetic_ratio.unwrap_or(1e-4), 0.0, 1.0, false, false, "until_kinetic_ratio")? }
        }
        "compress" => {
            only(s.inflation_steps.is_some(), "inflation_steps", "settle stages")?;
            only(s.until_max_overlap.is_some(), "until_max_overlap", "settle stages")?;
            only(s.until_kinetic_ratio.is_some(), "until_kinetic_ratio", "relax stages")?;
            only(s.duration.is_some(), "duration", "dynamic stages")?;
            let missing: Vec<&str> = WALLS.iter().copied().filter(|w| !bodies.iter().any(|b| b == w)).collect();
            if !missing.is_empty() {
                return Err(c.err(&k("kind"), format!("a compress stage needs bodies named bottom, left, right and top (a [sample] with walls, or [[body]] entries); missing: {}", missing.join(", "))));
            }
            StageKind::Compress {
                platen_velocity: c.positive(&k("platen_velocity"), s.platen_velocity.unwrap_or(0.2), "platen velocity (m/s, downward)")?,
                until_strain: c.range(&k("until_strain"), s.until_strain.unwrap_or(0.025), 0.0, 1.0, false, false, "until_strain")?,
            }
        }
        "dynamic" => {
            only(s.inflation_steps.is_some(), "inflation_steps", "settle stages")?;
            only(s.until_max_overlap.is_some(), "until_max_overlap", "settle stages")?;
            only(s.until_kinetic_ratio.is_some(), "until_kinetic_ratio", "relax stages")?;
            only(s.platen_velocity.is_some() || s.until_strain.is_some(), if s.platen_velocity.is_some() { "platen_velocity" } else { "until_strain" }, "compress stages")?;
            let duration = match s.duration {
                Some(d) => Some(c.positive(&k("duration"), d, "duration (s)")?),
                None => None,
            };
            if duration.is_none() && s.max_steps.is_none() {
                return Err(c.err(&base, "a dynamic stage needs duration (s) or max_steps"));
            }
            StageKind::Dynamic { duration }
        }
        other => return Err(c.err(&k("kind"), format!("unknown stage kind \"{other}\"; allowed: \"settle\", \"relax\", \"compress\", \"dynamic\""))),
    };
    let gravity = match &s.gravity {
        Some(g) => c.pair(&k("gravity"), g)?,
        None => [0.0, -9.81],
    };
    let default_max = match kind {
        StageKind::Settle { .. } => 400_000,
        StageKind::Relax { .. } => 200_000,
        _ => u64::MAX,
    };
    let mut motion = Vec::new();
    for (bname, m) in s.motion.unwrap_or_default() {
        let key = k(&format!("motion.{bname}"));
        if !bodies.contains(&bname) {
            return Err(c.err(
                &key,
                format!(
                    "no body is named \"{bname}\"; bodies: {}",
                    bodies.join(", ")
                ),
            ));
        }
        motion.push((bname, self::motion(c, &key, &m)?));
    }
    let kinetic_damping = {
        let on = s
            .kinetic_damping
            .unwrap_or(matches!(kind, StageKind::Relax { .. }));
        if on && !matches!(kind, StageKind::Settle { .. } | StageKind::Relax { .. }) {
            return Err(c.err(&k("kinetic_damping"), "kinetic damping stops the motion at every peak of the kinetic energy: only settle and relax stages take it"));
        }
        on
    };
    let safety = match s.safety {
        None => None,
        Some(_) if matches!(solver.time_step, TimeStep::Fixed(_)) => {
            return Err(c.err(&k("safety"), "a stage's safety factor scales the automatic time step: set solver.time_step = \"auto\", or leave the stage's safety out"));
        }
        Some(v) => Some(c.range(&k("safety"), v, 0.0, 1.0, false, true, "safety factor")?),
    };
    Ok(Stage {
        safety,
        velocity_reset_every: s.velocity_reset_every.unwrap_or(0),
        kinetic_damping,
        local_damping: c.range(
            &k("local_damping"),
            s.local_damping.unwrap_or(match kind {
                // packing: light damping lets the particles rearrange (README, decisions)
                StageKind::Settle { .. } => 0.1,
                // kinetic damping works best undamped: local damping overdamps the slow modes
                // and stretches its cycles
                StageKind::Relax { .. } if !kinetic_damping => 0.7,
                _ => 0.0,
            }),
            0.0,
            1.0,
            true,
            false,
            "local damping",
        )?,
        friction: s
            .friction
            .unwrap_or(!matches!(kind, StageKind::Settle { .. })),
        mass_scaling: {
            let kappa = s.mass_scaling.unwrap_or(1.0);
            if !(kappa.is_finite() && kappa >= 1.0) {
                return Err(c.err(&k("mass_scaling"), "mass scaling must be a number >= 1"));
            }
            if kappa > 1.0 && matches!(kind, StageKind::Dynamic { .. }) {
                return Err(c.err(&k("mass_scaling"), "mass scaling changes the dynamics: only settle, relax and compress stages take it"));
            }
            kappa
        },
        selective_mass_scaling: {
            let q = c.range(
                &k("selective_mass_scaling"),
                // packing stages end in an equilibrium that inertia does not shape: light
                // selective scaling by default (README, decisions); measurements exact
                s.selective_mass_scaling.unwrap_or(match kind {
                    StageKind::Settle { .. } | StageKind::Relax { .. } => DEFAULT_PACKING_SELECTIVE,
                    _ => 0.0,
                }),
                0.0,
                0.5,
                true,
                true,
                "selective mass scaling (the quantile of the triangles' time-step limits that sets the step)",
            )?;
            if q > 0.0 && matches!(kind, StageKind::Dynamic { .. }) {
                return Err(c.err(&k("selective_mass_scaling"), "mass scaling changes the dynamics: only settle, relax and compress stages take it"));
            }
            q
        },
        max_steps: c.at_least(
            &k("max_steps"),
            s.max_steps.unwrap_or(default_max),
            1,
            "max_steps",
        )?,
        record_every: c.at_least(
            &k("record_every"),
            s.record_every
                .unwrap_or(if matches!(kind, StageKind::Compress { .. }) {
                    200
                } else {
                    100
                }),
            1,
            "record_every",
        )?,
        inflation_steps: matches!(kind, StageKind::Settle { .. })
            .then(|| s.inflation_steps.unwrap_or(10_000)),
        name,
        kind,
        gravity,
        motion,
    })
}
