use fdem::solver::{energy::EnergyRow, StepSettings};
fn main() {
    let text = "[materials.rock]\ndamping = 0.0\n[contact]\nfriction_angle = 0.0\n[[body]]\nname = \"a\"\npolygon = [[0.0, 0.0], [0.1, 0.0], [0.1, 0.1], [0.0, 0.1]]\nvelocity = [1.0, 0.0]\nelement_size = 0.025\n[[body]]\nname = \"b\"\npolygon = [[0.1, 0.0], [0.2, 0.0], [0.2, 0.1], [0.1, 0.1]]\nvelocity = [-1.0, 0.0]\nelement_size = 0.025\n";
    let case = fdem::case::from_text("x.toml", text).unwrap();
    let scene = fdem::scene::build(&case).unwrap();
    let mut s = fdem::run::solver_for(&case, &scene);
    let dt = 0.2 * fdem::solver::timestep::critical(&s).min();
    let set = StepSettings {
        dt,
        gravity: [0.0, 0.0],
        track_energy: true,
    };
    for i in 0..600 {
        s.step(&set);
        if i % 20 == 0 {
            let e = EnergyRow::of(&s);
            println!(
                "{i} ke {:.5} strain {:.5} contact {:.5} total {:.5}",
                e.kinetic,
                e.strain,
                e.contact,
                e.kinetic + e.strain + e.contact
            );
        }
    }
}
