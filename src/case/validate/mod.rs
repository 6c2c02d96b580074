//! Raw case → [`Case`]: defaults, units (degrees → radians), resolved paths, and every range
//! check. This is the only place that rejects input; each rejection names the key and says what
//! is allowed.
//!
//! One file per section of the case file, run in this order (the first error wins): `[run]`,
//! `[materials]`, `[contact]`, `[mesh]`, `[sample]`, `[[body]]`, `[fracture]`, `[solver]`,
//! `[[stage]]`, `[output]`.

mod bodies;
mod check;
mod fracture;
mod materials;
mod mesh;
mod output;
mod run;
mod sample;
mod servo;
mod shear;
mod solver;
mod stage;

use super::raw::RawCase;
use super::*;
use crate::error::CaseError;
use check::Check;

type R<T> = Result<T, CaseError>;

/// Validates the raw case.
pub fn validate(src: Source, raw: RawCase) -> R<Case> {
    let c = Check { src: &src };
    let run = run::validate_run(&c, raw.run.unwrap_or_default())?;
    let materials = materials::validate_materials(&c, raw.materials.unwrap_or_default())?;
    let contact = materials::validate_contact(&c, raw.contact.unwrap_or_default())?;
    let mesh = mesh::validate_mesh(&c, raw.mesh.unwrap_or_default())?;
    let sample = match raw.sample {
        None => None,
        Some(s) => Some(sample::validate_sample(&c, s, &materials)?),
    };
    if let Some(s) = &sample {
        sample::check_shrink(&c, s, &mesh)?;
    }
    let bodies = bodies::validate_bodies(
        &c,
        raw.body.unwrap_or_default(),
        sample.as_ref(),
        &materials,
    )?;
    if sample.is_none() && bodies.is_empty() {
        return Err(CaseError {
            file: Some(src.file.clone()),
            ..CaseError::new("the case has no [sample] and no [[body]]: nothing to simulate")
        });
    }
    let fracture = match raw.fracture {
        None => None,
        Some(f) => Some(fracture::validate_fracture(&c, f, &materials)?),
    };
    let solver = solver::validate_solver(&c, raw.solver.unwrap_or_default())?;
    let body_names: Vec<String> = sample
        .iter()
        .flat_map(|s| s.wall_names().iter().map(|w| w.to_string()))
        .chain(bodies.iter().map(|b| b.name.clone()))
        .collect();
    let shear_box = shear::ShearBox::of(sample.as_ref(), &bodies);
    let mut stages: Vec<Stage> = Vec::new();
    for (i, s) in raw.stage.unwrap_or_default().into_iter().enumerate() {
        stages.push(stage::validate_stage(
            &c,
            i,
            s,
            &stages,
            &body_names,
            &shear_box,
            &solver,
        )?);
    }
    let output = output::validate_output(
        &c,
        raw.output.unwrap_or_default(),
        fracture.is_some(),
        sample.is_some(),
        &body_names,
    )?;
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
