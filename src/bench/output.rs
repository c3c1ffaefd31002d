//! Everything a bench writes, computed from its finished runs: `runs.csv`, `summary.json`,
//! `summary.md`, `ompl/<scene>.log` and `plots/<scene>.png` + `plots/all.png`. Every file is
//! written to a temporary name and renamed, so an interrupted write never leaves half a file.

use super::stats::{self, Cell};
use super::{ompl, plot, Machine, Run};
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// How and where a bench ran; stored in `summary.json` so `merge` can carry it on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BenchInfo {
    pub tapom_version: String,
    pub machine: Machine,
    pub started_unix: u64,
    /// Wall time of the whole bench (summed over shards after a merge).
    pub wall_s: f64,
    pub jobs: usize,
    pub seed0: u64,
    pub trials: u32,
    /// `i/n`, or `merged` after `tapom bench merge`.
    pub shard: String,
    pub motion: String,
    pub smooth: bool,
    pub overrides: Vec<String>,
    /// The scenes' files.
    pub scene_files: Vec<String>,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Summary {
    pub info: BenchInfo,
    pub cells: Vec<Cell>,
}

/// A scene or planner name as a file name.
pub fn file_stem(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = path.with_extension("tmp~");
    std::fs::write(&tmp, bytes).map_err(|e| Error::io(&tmp, "cannot write", e))?;
    std::fs::rename(&tmp, path).map_err(|e| Error::io(path, "cannot write", e))
}

fn mkdir(p: &Path) -> Result<()> {
    std::fs::create_dir_all(p).map_err(|e| Error::io(p, "cannot create the folder", e))
}

/// `runs.csv` as text.
pub fn runs_csv(runs: &[Run]) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in runs {
        // serialising plain fields into memory cannot fail
        let _ = w.serialize(r);
    }
    String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
}

/// Reads a `runs.csv` written by a bench (any shard).
pub fn read_runs(path: &Path) -> Result<Vec<Run>> {
    let mut rd = csv::Reader::from_path(path).map_err(|e| Error::Syntax {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    rd.deserialize()
        .enumerate()
        .map(|(i, r)| {
            r.map_err(|e| Error::Syntax {
                path: path.to_path_buf(),
                message: format!("row {}: {e}", i + 2),
            })
        })
        .collect()
}

fn opt(v: Option<f64>) -> String {
    v.map(|v| format!("{v:.2}")).unwrap_or_else(|| "-".into())
}

/// `summary.md`: the protocol, then one table per scene.
pub fn summary_md(info: &BenchInfo, cells: &[Cell]) -> String {
    let (scenes, _) = stats::order_cells(cells);
    let limit = cells.iter().map(|c| c.time_limit_s).fold(0.0, f64::max);
    // merged benches may differ in trials per cell; say so instead of one number
    let tmin = cells.iter().map(|c| c.trials).min().unwrap_or(0);
    let tmax = cells.iter().map(|c| c.trials).max().unwrap_or(0);
    let trials = if tmin == tmax {
        format!("{tmax} trial(s)")
    } else {
        format!("{tmin} to {tmax} trials per planner (see each row)")
    };
    let mut s = format!(
        "# tapom bench\n\nMeasured on `{}` ({}, {} logical CPUs) with {} parallel job(s), tapom {}, \
         started {} UTC, {:.0} s of wall time. Time limit {} s per run, {} with seeds from {}, \
         motion check `{}`{}{}.\n\n\
         *Average time* counts a failed trial at the time limit (the paper's protocol); *average \
         successful time* averages the successful trials only; median and p90 are over all trials \
         with failures at the limit. Times are planning times (to a path that passed the dense \
         re-check), smoothing excluded.\n",
        info.machine.host,
        info.machine.cpu,
        info.machine.logical_cpus,
        info.jobs,
        info.tapom_version,
        ompl::utc_string(info.started_unix),
        info.wall_s,
        limit,
        trials,
        info.seed0,
        info.motion,
        if info.smooth { "" } else { ", no smoothing" },
        if info.overrides.is_empty() {
            String::new()
        } else {
            format!(", overrides {}", info.overrides.join(" "))
        },
    );
    for scene in scenes {
        s.push_str(&format!(
            "\n## {scene}\n\n| planner | success | avg time (s) | avg successful time (s) | median (s) | p90 (s) | cpu (s) | collision checks | checks/s | path length (rad) |\n|---|---|---|---|---|---|---|---|---|---|\n"
        ));
        for c in cells.iter().filter(|c| c.scene == scene) {
            s.push_str(&format!(
                "| {} | {}/{} ({:.0} %) | {:.2} | {} | {:.2} | {:.2} | {:.2} | {:.0} | {:.2} M | {} |\n",
                c.planner,
                c.successes,
                c.trials,
                100.0 * c.success_rate,
                c.avg_time_s,
                opt(c.avg_success_time_s),
                c.median_time_s,
                c.p90_time_s,
                c.avg_cpu_s,
                c.avg_collision_checks,
                c.median_checks_per_s / 1e6,
                opt(c.avg_joint_path_length),
            ));
        }
    }
    s
}

/// Writes every output of a bench into `dir` and returns the cells.
pub fn write_all(dir: &Path, info: &BenchInfo, runs: &[Run]) -> Result<Vec<Cell>> {
    mkdir(dir)?;
    write_atomic(&dir.join("runs.csv"), runs_csv(runs).as_bytes())?;
    let cells = stats::cells(runs);
    let summary = Summary {
        info: info.clone(),
        cells: cells.clone(),
    };
    write_atomic(
        &dir.join("summary.json"),
        serde_json::to_string_pretty(&summary)
            .unwrap_or_default()
            .as_bytes(),
    )?;
    write_atomic(&dir.join("summary.md"), summary_md(info, &cells).as_bytes())?;
    let (scenes, _) = stats::order(runs);
    let ompl_dir = dir.join("ompl");
    let plot_dir = dir.join("plots");
    mkdir(&ompl_dir)?;
    mkdir(&plot_dir)?;
    let setup = format!(
        "tapom {} bench\nscenes: {}\nmotion check: {}\nsmoothing: {}\noverrides: {}",
        info.tapom_version,
        info.scene_files.join(" "),
        info.motion,
        info.smooth,
        info.overrides.join(" ")
    );
    for scene in &scenes {
        let rs: Vec<&Run> = runs.iter().filter(|r| &r.scene == scene).collect();
        let total: f64 = rs.iter().map(|r| r.total_s).sum();
        let h = ompl::Header {
            scene,
            setup: &setup,
            machine: &info.machine,
            started_unix: info.started_unix,
            seed0: info.seed0,
            total_s: total,
        };
        let p = ompl_dir.join(format!("{}.log", file_stem(scene)));
        write_atomic(&p, ompl::write(&h, &rs).as_bytes())?;
        let cs: Vec<Cell> = cells
            .iter()
            .filter(|c| &c.scene == scene)
            .cloned()
            .collect();
        let png = plot_dir.join(format!("{}.png", file_stem(scene)));
        plot::figure(&png, &cs).map_err(|e| Error::field(&png, "plot", scene, e))?;
    }
    if !cells.is_empty() {
        let png = plot_dir.join("all.png");
        plot::figure(&png, &cells).map_err(|e| Error::field(&png, "plot", "all", e))?;
    }
    Ok(cells)
}

/// Joins shard folders: their runs (a run present twice, same scene, planner and seed, is
/// an error, since it means two shards overlapped) and their info, then writes everything into
/// `out`.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<Vec<Cell>> {
    let mut runs: Vec<Run> = Vec::new();
    let mut info: Option<BenchInfo> = None;
    for d in dirs {
        let sp = d.join("summary.json");
        let text = std::fs::read_to_string(&sp).map_err(|e| Error::io(&sp, "cannot read", e))?;
        let s: Summary = serde_json::from_str(&text).map_err(|e| Error::Syntax {
            path: sp.clone(),
            message: e.to_string(),
        })?;
        info = Some(match info {
            None => s.info,
            Some(mut i) => {
                i.wall_s += s.info.wall_s;
                i.started_unix = i.started_unix.min(s.info.started_unix);
                i.trials = i.trials.max(s.info.trials);
                for f in s.info.scene_files {
                    if !i.scene_files.contains(&f) {
                        i.scene_files.push(f);
                    }
                }
                i
            }
        });
        let rp = d.join("runs.csv");
        for r in read_runs(&rp)? {
            if runs
                .iter()
                .any(|o| o.scene == r.scene && o.planner == r.planner && o.seed == r.seed)
            {
                return Err(Error::field(
                    &rp,
                    "run",
                    format!("{} {} seed {}", r.scene, r.planner, r.seed),
                    "is also in an earlier folder: the shards overlap",
                ));
            }
            runs.push(r);
        }
    }
    let Some(mut info) = info else {
        return Err(Error::field(
            Path::new("<command line>"),
            "DIR",
            "",
            "give at least one bench folder to merge",
        ));
    };
    info.shard = "merged".into();
    runs.sort_by_key(|r| (r.trial, r.seed));
    let (scenes, planners) = stats::order(&runs);
    runs.sort_by_key(|r| {
        (
            r.trial,
            scenes.iter().position(|s| s == &r.scene),
            planners.iter().position(|p| p == &r.planner),
        )
    });
    write_all(out, &info, &runs)
}
