//! A solver for a case's built scene, its contact law, and the thread pool it runs in.

use super::{Inflation, Solver};
use crate::case::Case;
use crate::contact::ContactLaw;
use crate::model::Model;
use crate::scene::{BodyKind, Scene};

/// The contact law of a case: penalties and μ = tan(friction angle).
pub(crate) fn contact_law(case: &Case) -> ContactLaw {
    ContactLaw {
        pn: case.contact.normal_penalty,
        pt: case.contact.tangential_penalty,
        mu: case.contact.friction_angle.tan(),
        model: case.contact.tangential_model,
    }
}

/// μ = tan(`contact.wall_friction_angle`) for pairs with a wall or any kinematic body.
pub(crate) fn wall_friction(case: &Case) -> f64 {
    case.contact.wall_friction_angle.tan()
}

/// A solver for a built scene (the generated particles are registered for gradual inflation).
pub fn for_scene(case: &Case, scene: &Scene) -> Solver {
    let model = Model::from_scene(case, scene);
    let mut s = Solver::new(model, contact_law(case));
    s.config.wall_mu = wall_friction(case);
    if let Some(rep) = &scene.sample {
        let (bodies, centres) = scene
            .bodies
            .iter()
            .enumerate()
            .filter(|(_, b)| matches!(b.kind, BodyKind::Particle { .. }))
            .map(|(i, b)| (i as u32, b.centre))
            .unzip();
        s.state.inflation = Some(Inflation {
            lambda: rep.lambda,
            bodies,
            centres,
            first: true,
            max_radius: 0.0,
        });
    }
    s
}

/// A thread pool of the requested size (0 = all cores), local to one run. Results do not depend
/// on its size (see `docs/architecture.md`, determinism).
pub fn thread_pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool")
}
