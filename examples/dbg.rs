use tapom::Scene;
use tapom::collision::MotionCheck;
use std::time::Instant;
fn main() {
    let name = std::env::args().nth(1).unwrap_or("window".into());
    let scene = Scene::load(format!("scenes/{name}.toml")).unwrap();
    let c = scene.checker();
    let edges = tapom::collision::samples::short_edges(&c, 2000, 0.1, 3);
    for _ in 0..20 {
        c.reset_counters();
        let t = Instant::now();
        let mut n = 0;
        for (a, b) in &edges { n += c.motion_valid(a, b, MotionCheck::CERTIFIED) as usize; }
        let el = t.elapsed().as_secs_f64();
        if true { println!("{:.0} edges/s ({n} valid), {:.1} states per edge", edges.len() as f64 / el, c.counters().states as f64 / edges.len() as f64); }
    }
}
