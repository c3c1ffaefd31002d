//! `tapom bench`: runs every (scene, planner, trial), in parallel when asked, with a progress
//! bar, saving each finished run at once (an interrupted bench keeps what it measured), then
//! writes the tables, OMPL logs and plots. `tapom bench merge` joins shard folders.

use rayon::prelude::*;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::{Instant, SystemTime, UNIX_EPOCH};
use tapom::bench::output::{self, BenchInfo};
use tapom::bench::{self, Machine, Run, RunSettings, Shard, Variant};
use tapom::planning::PlannerKind;
use tapom::{Error, Scene};

#[derive(clap::Subcommand)]
pub enum BenchCommand {
    /// Join the output folders of `--shard` runs into one summary, OMPL logs and plots.
    Merge {
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Where the merged outputs go.
        #[arg(long)]
        out: PathBuf,
    },
}

#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct BenchArgs {
    #[command(subcommand)]
    pub command: Option<BenchCommand>,
    /// Scene files, e.g. `scenes/*.toml`.
    #[arg(required = true)]
    pub scenes: Vec<PathBuf>,
    /// Comma-separated planners, or `all`.
    #[arg(long, value_delimiter = ',', default_value = "all")]
    pub planners: Vec<String>,
    /// Trials per (scene, planner); trial t plans with seed S0 + t.
    #[arg(long, default_value_t = 10)]
    pub trials: u32,
    /// Planning time limit per run (s). The paper's 600 s on an i9 scaled to this 2-core
    /// machine and tapom's step size (see BENCHMARKS.md).
    #[arg(long, default_value_t = 30.0)]
    pub time_limit: f64,
    /// First seed S0.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Runs in parallel (each run is single-threaded); more jobs than free cores inflate times.
    #[arg(long, default_value_t = 1)]
    pub jobs: usize,
    /// Run only slice i of n (0 <= i < n), for a cluster job array; join with `bench merge`.
    #[arg(long)]
    pub shard: Option<String>,
    /// Output folder (created).
    #[arg(long, default_value = "bench-out")]
    pub out: PathBuf,
    /// Override a planner parameter for every run: `--param alpha=0.5` (repeatable).
    #[arg(long = "param", value_name = "NAME=VALUE")]
    pub params: Vec<String>,
    /// Run each planner once per value: `--sweep alpha=0.5,1,2` (repeatable: every combination).
    #[arg(long, value_name = "NAME=V1,V2,...")]
    pub sweep: Vec<String>,
    /// Edge check: "certified" (default) or "discrete".
    #[arg(long, default_value = "certified")]
    pub motion: String,
    /// Do not shortcut the paths (planning times exclude smoothing either way).
    #[arg(long)]
    pub no_smooth: bool,
    /// Also write a rerun recording of every run to OUT/rrd/ (feature `rerun`).
    #[arg(long)]
    pub rrd: bool,
}

fn cl_err(field: &str, value: impl std::fmt::Debug, reason: impl Into<String>) -> Error {
    Error::field(Path::new("<command line>"), field, value, reason)
}

fn split_kv(flag: &str, s: &str) -> Result<(String, String), Error> {
    s.split_once('=')
        .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
        .ok_or_else(|| cl_err(flag, s, "expected NAME=VALUE"))
}

/// The planner variants: each planner, times every combination of the sweeps.
fn variants(a: &BenchArgs) -> Result<Vec<Variant>, Error> {
    let names: Vec<&str> = PlannerKind::ALL.iter().map(|k| k.name()).collect();
    let mut kinds = Vec::new();
    for p in &a.planners {
        if p == "all" {
            kinds.extend(PlannerKind::ALL);
        } else {
            kinds.push(PlannerKind::parse(p).ok_or_else(|| {
                cl_err(
                    "--planners",
                    p,
                    format!("use `all` or some of: {}", names.join(", ")),
                )
            })?);
        }
    }
    kinds.dedup();
    let mut combos: Vec<Vec<(String, String)>> = vec![Vec::new()];
    for s in &a.sweep {
        let (k, vs) = split_kv("--sweep", s)?;
        let values: Vec<&str> = vs
            .split(',')
            .map(str::trim)
            .filter(|v| !v.is_empty())
            .collect();
        if values.is_empty() {
            return Err(cl_err("--sweep", s, "give at least one value"));
        }
        let mut probe = tapom::params::PlannerParams::default();
        for v in &values {
            bench::set_param(&mut probe, &k, v).map_err(|e| cl_err("--sweep", s, e))?;
        }
        combos = combos
            .into_iter()
            .flat_map(|c| {
                let k = &k;
                values.iter().map(move |v| {
                    let mut c = c.clone();
                    c.push((k.clone(), v.to_string()));
                    c
                })
            })
            .collect();
    }
    Ok(kinds
        .iter()
        .flat_map(|&kind| {
            combos.iter().map(move |c| {
                let mut v = Variant::plain(kind);
                for (k, val) in c {
                    v.label.push_str(&format!(" {k}={val}"));
                }
                v.overrides = c.clone();
                v
            })
        })
        .collect())
}

pub fn run(a: &BenchArgs) -> Result<i32, Error> {
    if let Some(BenchCommand::Merge { dirs, out }) = &a.command {
        let cells = output::merge(dirs, out)?;
        println!(
            "merged {} folder(s): {} cells written to {}",
            dirs.len(),
            cells.len(),
            out.display()
        );
        return Ok(0);
    }
    if !(a.time_limit.is_finite() && a.time_limit > 0.0) {
        return Err(cl_err(
            "--time-limit",
            a.time_limit,
            "must be a positive number of seconds",
        ));
    }
    if a.trials == 0 {
        return Err(cl_err("--trials", a.trials, "must be at least 1"));
    }
    if a.jobs == 0 {
        return Err(cl_err("--jobs", a.jobs, "must be at least 1"));
    }
    let shard = match &a.shard {
        Some(s) => Shard::parse(s).map_err(|e| cl_err("--shard", s, e))?,
        None => Shard::ALL,
    };
    // the resolution is a placeholder: each run steps by its own `motion_resolution`
    let motion = super::parse_motion(&a.motion, 1.0)?;
    if a.rrd && !cfg!(feature = "rerun") {
        return Err(cl_err("--rrd", true, super::NO_RERUN));
    }
    let overrides = a
        .params
        .iter()
        .map(|s| split_kv("--param", s))
        .collect::<Result<Vec<_>, _>>()?;
    let variants = variants(a)?;
    let settings = RunSettings {
        time_limit: a.time_limit,
        motion,
        smooth: !a.no_smooth,
        overrides,
    };
    // load and check everything before the first run, so bad input never wastes a bench
    let mut scenes = Vec::new();
    for p in &a.scenes {
        let s = Scene::load(p)?;
        let checker = s.checker();
        s.validate_query(&checker)?;
        if let Some(o) = scenes.iter().find(|o: &&Scene| o.name == s.name) {
            return Err(Error::field(
                p,
                "name",
                &s.name,
                format!(
                    "is also the name of {}: scene names label the results",
                    o.path.display()
                ),
            ));
        }
        scenes.push(s);
    }
    let mut params = Vec::new();
    for s in &scenes {
        let mut row = Vec::new();
        for v in &variants {
            row.push(
                bench::run_params(s, v, &settings)
                    .map_err(|e| cl_err("--param/--sweep", &v.label, e))?,
            );
        }
        params.push(row);
    }
    let keys = bench::run_keys(scenes.len(), variants.len(), a.trials, a.seed, shard);
    std::fs::create_dir_all(&a.out)
        .map_err(|e| Error::io(&a.out, "cannot create the folder", e))?;
    if a.rrd {
        let d = a.out.join("rrd");
        std::fs::create_dir_all(&d).map_err(|e| Error::io(&d, "cannot create the folder", e))?;
    }
    let csv_path = a.out.join("runs.csv");
    let file =
        std::fs::File::create(&csv_path).map_err(|e| Error::io(&csv_path, "cannot write", e))?;
    let sink = Mutex::new(csv::Writer::from_writer(file));

    let started_unix = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    let t0 = Instant::now();
    let total = keys.len();
    let tty = std::io::stderr().is_terminal();
    let bar = indicatif::ProgressBar::new(total as u64);
    if tty {
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:30} {pos}/{len} runs, {elapsed} elapsed, ~{eta} left  {msg}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
    } else {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    eprintln!(
        "bench: {} scene(s) x {} planner(s) x {} trial(s) = {} run(s){}, {} s limit, {} job(s), output {}",
        scenes.len(),
        variants.len(),
        a.trials,
        total,
        if shard.count > 1 {
            format!(" in shard {}/{}", shard.index, shard.count)
        } else {
            String::new()
        },
        a.time_limit,
        a.jobs,
        a.out.display()
    );
    let done = std::sync::atomic::AtomicUsize::new(0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.jobs)
        .build()
        .map_err(|e| cl_err("--jobs", a.jobs, e.to_string()))?;
    let results: Vec<Result<Run, Error>> = pool.install(|| {
        keys.par_iter()
            .map(|k| {
                let scene = &scenes[k.scene];
                let variant = &variants[k.variant];
                let p = &params[k.scene][k.variant];
                let run = run_key(a, scene, variant, p, &settings, *k)?;
                if let Ok(mut w) = sink.lock() {
                    let _ = w.serialize(&run);
                    let _ = w.flush();
                }
                let n = done.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1;
                let line = format!(
                    "[{n}/{total}] {} {} seed {}: {}",
                    run.scene,
                    run.planner,
                    run.seed,
                    if run.success {
                        format!("solved in {:.2} s", run.time_s)
                    } else {
                        format!("failed at `{}` after {:.2} s", run.failed_stage, run.time_s)
                    }
                );
                if tty {
                    bar.set_message(line);
                    bar.inc(1);
                } else {
                    let mut e = std::io::stderr().lock();
                    let _ = writeln!(e, "{line}");
                }
                Ok(run)
            })
            .collect()
    });
    bar.finish_and_clear();
    let runs = results.into_iter().collect::<Result<Vec<Run>, Error>>()?;
    let info = BenchInfo {
        tapom_version: env!("CARGO_PKG_VERSION").into(),
        machine: Machine::this(),
        started_unix,
        wall_s: t0.elapsed().as_secs_f64(),
        jobs: a.jobs,
        seed0: a.seed,
        trials: a.trials,
        shard: format!("{}/{}", shard.index, shard.count),
        motion: a.motion.clone(),
        smooth: !a.no_smooth,
        overrides: a.params.clone(),
        scene_files: a.scenes.iter().map(|p| p.display().to_string()).collect(),
    };
    let cells = output::write_all(&a.out, &info, &runs)?;
    print!("{}", output::summary_md(&info, &cells));
    println!(
        "\nwrote {}/{{runs.csv, summary.json, summary.md, ompl/, plots/}}",
        a.out.display()
    );
    Ok(0)
}

/// One run, recorded when `--rrd` is on.
fn run_key(
    a: &BenchArgs,
    scene: &Scene,
    variant: &Variant,
    params: &tapom::params::PlannerParams,
    settings: &RunSettings,
    key: bench::RunKey,
) -> Result<Run, Error> {
    if !a.rrd {
        let (run, _) = bench::run_one(
            scene,
            variant,
            params,
            settings,
            key,
            &mut tapom::events::NullObserver,
        );
        return Ok(run);
    }
    let file = a.out.join("rrd").join(format!(
        "{}-{}-seed{}.rrd",
        output::file_stem(&scene.name),
        output::file_stem(&variant.label),
        key.seed
    ));
    record_run(scene, variant, params, settings, key, &file)
}

#[cfg(feature = "rerun")]
fn record_run(
    scene: &Scene,
    variant: &Variant,
    params: &tapom::params::PlannerParams,
    settings: &RunSettings,
    key: bench::RunKey,
    file: &Path,
) -> Result<Run, Error> {
    let Some(mut rec) = super::recorder(scene, super::Sink::new(Some(file), None))? else {
        return Err(cl_err("--rrd", file, "no recorder was opened"));
    };
    let (run, report) = bench::run_one(scene, variant, params, settings, key, &mut rec);
    if let Some(t) = &report.trajectory {
        rec.log_trajectory(t, &scene.checker());
    }
    rec.finish().map_err(|e| cl_err("--rrd", file, e))?;
    Ok(run)
}

#[cfg(not(feature = "rerun"))]
fn record_run(
    _scene: &Scene,
    _variant: &Variant,
    _params: &tapom::params::PlannerParams,
    _settings: &RunSettings,
    _key: bench::RunKey,
    file: &Path,
) -> Result<Run, Error> {
    Err(cl_err("--rrd", file, super::NO_RERUN))
}
