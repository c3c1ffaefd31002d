use rand::SeedableRng;
use std::time::Instant;
use tapom::collision::MotionCheck;
use tapom::planning::{rrt_connect, validity::CheckerSpace, Budget, Problem, Settings};
use tapom::Scene;
fn main() {
    let name = std::env::args().nth(1).unwrap_or("window".into());
    let scene = Scene::load(format!("scenes/{name}.toml")).unwrap();
    let c = scene.checker();
    let p = Problem {
        validity: CheckerSpace {
            checker: &c,
            motion: MotionCheck::CERTIFIED,
        },
        start: scene.start.clone(),
        goal: scene.goal.clone(),
        bounds: scene.robot.limits(),
    };
    let s = Settings::of(&scene.params);
    let mut times = vec![];
    for seed in 0..30 {
        c.reset_counters();
        let t = Instant::now();
        let r = rrt_connect::plan(
            &p,
            &s,
            &Budget::seconds(10.0),
            &mut rand_pcg::Pcg64::seed_from_u64(seed),
        );
        let el = t.elapsed().as_secs_f64() * 1e3;
        times.push(el);
        let k = c.counters();
        if seed < 5 {
            println!(
                "seed {seed}: {} {:.2} ms, iters {}, motions {}, states {}, info {:?}",
                r.path.is_some(),
                el,
                r.iterations,
                k.motions,
                k.states,
                r.info
            );
        }
    }
    times.sort_by(|a, b| a.partial_cmp(b).unwrap());
    println!("{name}: median {:.2} ms p90 {:.2} ms", times[15], times[27]);
}
