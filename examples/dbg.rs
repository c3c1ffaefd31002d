use std::time::Instant;
use tapom::Scene;
fn main() {
    for name in ["window", "bt", "ra", "ci"] {
        let t = Instant::now();
        let scene = Scene::load(format!("scenes/{name}.toml")).unwrap();
        let c = scene.checker();
        let el = t.elapsed().as_secs_f64() * 1e3;
        let t = Instant::now();
        let _c2 = scene.checker();
        let el2 = t.elapsed().as_secs_f64() * 1e3;
        let names: Vec<String> = c
            .compiled
            .pruned
            .iter()
            .map(|&(a, b)| format!("{}-{}", c.model.bodies[a].name, c.model.bodies[b].name))
            .collect();
        println!(
            "{name}: load+checker {el:.1} ms, again {el2:.2} ms; {} pairs kept, pruned {names:?}",
            c.compiled.pairs.len()
        );
    }
}
