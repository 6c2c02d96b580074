//! The surface-aware potential's masks vanish on the whole outline.

use super::Model;
use crate::case;
use crate::contact::masked::pieces;

/// A coarse heptagon (one element across: a triangulation of its corners, no interior node) and
/// a thin wall meshed across its thickness.
const SCENE: &str = "[materials.rock]\n\
    [[body]]\nname = \"grain\"\npolygon = [[0.0, 0.0], [0.01, -0.002], [0.018, 0.004], [0.02, 0.012], [0.012, 0.019], [0.003, 0.017], [-0.003, 0.008]]\nelement_size = 0.05\n\
    [[body]]\nname = \"wall\"\npolygon = [[-0.02, -0.02], [0.04, -0.02], [0.04, -0.015], [-0.02, -0.015]]\nmotion = \"fixed\"\nelement_size = 0.02\n";

#[test]
fn the_packing_potential_vanishes_at_every_outline_node() {
    let case = case::from_text("t.toml", SCENE).unwrap();
    let scene = crate::scene::build(&case).unwrap();
    let m = Model::from_scene(&case, &scene);
    let mut on_outline = vec![false; m.x.len()];
    for &t in &m.surface {
        for k in 0..3 {
            if m.surface_edges[t as usize] & (1 << k) != 0 {
                on_outline[m.tri[t as usize][k] as usize] = true;
                on_outline[m.tri[t as usize][(k + 1) % 3] as usize] = true;
            }
        }
    }
    // φ = 3 min_{m∈S} λ_m is 3 at node j iff S = {j}, and 0 at every other node
    let phi_at = |mask: u8, j: usize| if pieces(mask) == 1 << j { 3.0 } else { 0.0 };
    let mut apexes = 0;
    for &t in &m.surface {
        let t = t as usize;
        for j in 0..3 {
            if on_outline[m.tri[t][j] as usize] {
                assert_eq!(phi_at(m.potential_mask(t), j), 0.0, "triangle {t} node {j}");
                if phi_at(m.surface_edges[t], j) != 0.0 {
                    apexes += 1;
                    assert!(m.apex_on_outline[t]);
                }
            }
        }
    }
    // the boundary edges alone would put the potential's peak on the outline somewhere
    assert!(apexes >= 2, "{apexes}");
    // triangles whose outline nodes all lie on their own boundary edges keep their mask
    for &t in &m.surface {
        if !m.apex_on_outline[t as usize] {
            assert_eq!(m.potential_mask(t as usize), m.surface_edges[t as usize]);
        }
    }
}
