//! `tapom topology`: the high-level analysis of a scene (contacts, loops, channels, channel
//! graph, ranked paths).

use super::params::ParamOverrides;
use std::path::Path;
use tapom::events::NullObserver;
use tapom::topology::{self, NodeId};
use tapom::{Error, Scene};

pub fn run(
    path: &Path,
    seed: u64,
    overrides: &ParamOverrides,
    as_json: bool,
    sink: super::Sink,
) -> Result<i32, Error> {
    let scene = Scene::load(path)?;
    let mut params = scene.params.clone();
    overrides.apply(&mut params);
    params.validate().map_err(|(k, v, r)| {
        Error::field(
            Path::new("<command line>"),
            format!("--{}", k.replace('_', "-")),
            v,
            r,
        )
    })?;
    let checker = scene.checker();
    scene.validate_query(&checker)?;
    let t = std::time::Instant::now();
    let mut recorder = super::recorder(&scene, sink)?;
    let topo = match recorder.as_mut() {
        Some(r) => topology::analyze(&scene, &checker, &params, seed, r),
        None => topology::analyze(&scene, &checker, &params, seed, &mut NullObserver),
    };
    #[cfg(feature = "rerun")]
    if let Some(r) = recorder {
        r.finish().map_err(|e| sink.error(e))?;
    }
    let secs = t.elapsed().as_secs_f64();
    if as_json {
        let mut v = topo.to_json();
        v["scene"] = serde_json::json!(scene.name);
        v["seed"] = serde_json::json!(seed);
        v["time_s"] = serde_json::json!(secs);
        println!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
        return Ok(0);
    }
    let name = |i: usize| topo.segment_names[i].as_str();
    println!(
        "scene {}: {} segments, {} contacts, {} loops, {} channels ({:.3} s)",
        scene.name,
        topo.segment_names.len(),
        topo.contacts.contacts.len(),
        topo.loops.len(),
        topo.channels.len(),
        secs
    );
    println!("\nloops (smallest first):");
    for (i, l) in topo.loops.iter().enumerate() {
        let segs: Vec<&str> = l.segments.iter().map(|&s| name(s)).collect();
        println!(
            "  {i:>3} {:<11} {}  [{}]",
            l.status.as_str(),
            l.reason,
            segs.join(", ")
        );
    }
    if topo.loops_truncated {
        println!(
            "  (loop search hit loop_steps = {}: raise it to find longer loops)",
            params.loop_steps
        );
    }
    println!("\nchannels:");
    println!(
        "  {:>3} {:>26} {:>22} {:>8} {:>7} {:>8} {:>7} {:>7} {:>7} {:>6} {:>7}",
        "id",
        "opening centre",
        "normal",
        "area",
        "r_in",
        "open",
        "open r",
        "thick",
        "w_reach",
        "w_pass",
        "weight"
    );
    println!("  (area and r_in: the paper's contact polygon; open, open r: the free aperture)");
    for c in &topo.channels {
        let f = |v: nalgebra::Vector3<f64>| format!("[{:.3}, {:.3}, {:.3}]", v.x, v.y, v.z);
        println!(
            "  {:>3} {:>26} {:>22} {:>8.4} {:>7.4} {:>8.4} {:>7.4} {:>7.4} {:>7.3} {:>6.3} {:>7.3}",
            c.id,
            f(c.aperture.center),
            f(c.plane.normal),
            c.area,
            c.inscribed_radius,
            c.aperture.area,
            c.aperture.inscribed_radius,
            c.thickness,
            topo.w_reach[c.id],
            topo.w_pass[c.id],
            topo.weights[c.id]
        );
    }
    println!(
        "\nchannel graph edges (w_e = xi / d > epsilon = {}):",
        params.epsilon
    );
    for e in &topo.graph.edges {
        println!(
            "  {:>5} - {:<5} xi {:.3}  d {:.3} m  w_e {:.3}",
            e.from.to_string(),
            e.to.to_string(),
            e.xi,
            e.distance,
            e.weight
        );
    }
    println!("\npaths (best first, at most {} edges):", params.l_max);
    for (rank, p) in topo.paths.iter().take(10).enumerate() {
        let nodes: Vec<String> = p.nodes.iter().map(NodeId::to_string).collect();
        println!(
            "  {}{rank:>2} score {:.4}  {}",
            if rank == 0 { "P*" } else { "  " },
            p.score,
            nodes.join(" -> ")
        );
    }
    if topo.paths.len() > 10 {
        println!("  ... {} more", topo.paths.len() - 10);
    }
    if topo.paths.is_empty() {
        println!("  none: no chain of channel-graph edges joins start and goal");
    }
    println!(
        "\ntimings: {}",
        topo.timings
            .iter()
            .map(|(k, v)| format!("{k} {v:.3} s"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(0)
}
