//! `fdem generate`: the sample only (grading → polygons → placement → mesh → inflation).

use super::{load_case, CaseArgs};
use crate::case::Case;
use crate::error::Failure;
use crate::io::{self, summary::Summary};
use crate::scene::{self, Scene};
use crate::solver::build::thread_pool;
use std::time::Instant;

pub fn generate(args: &CaseArgs) -> Result<(), Failure> {
    let case = load_case(args)?;
    let t0 = Instant::now();
    let scene = thread_pool(case.run.threads).install(|| scene::build(&case))?;
    let _lock = io::prepare_output(&case)?;
    io::sample::write(&case, &scene)?;
    let mut summary = Summary::head(&case, &scene);
    summary.generate_wall_seconds = Some(t0.elapsed().as_secs_f64());
    summary.write(&case)?;
    if !args.quiet {
        print_scene(&case, &scene);
        eprintln!("wrote {}", case.run.output.display());
    }
    Ok(())
}

pub(super) fn print_scene(case: &Case, scene: &Scene) {
    if let Some(s) = &scene.sample {
        eprintln!(
            "sample: {} particles, porosity {:.4} (target {:.4}), n0 = {:.4}, lambda = {:.4}, omega = {}",
            s.particles, s.porosity_achieved, s.porosity_target, s.n0, s.lambda, s.omega
        );
        for c in &s.classes {
            eprintln!(
                "  class d = [{:.4}, {:.4}] m: {:5} particles, fraction {:.4} (target {:.4})",
                c.d[0], c.d[1], c.count, c.fraction_achieved, c.fraction_target
            );
        }
    }
    eprintln!(
        "{}: {} bodies, {} triangles, {} nodes",
        case.run.name,
        scene.bodies.len(),
        scene.triangles(),
        scene.nodes()
    );
}
