//! The scene editor's document: the scene file being segmented, where every edit can be
//! undone, each edit is validated like a loaded file, and saving rewrites only what changed.
//!
//! The desktop app is one caller; tests drive the same methods directly, so the editing rules
//! (unique names, valid sizes, what undo restores) are checked without a window. The document
//! owns a validated [`Scene`] at all times: an edit that would make the file invalid (a zero
//! size, NaN) is refused with the loader's error and leaves the document as it was.

use super::file::{ObstacleSpec, PartSpec, QuerySpec};
use super::Scene;
use crate::error::{Error, Result};
use crate::segment::ProposedObstacle;
use std::path::{Path, PathBuf};

/// A part of the scene file: `obstacles[obstacle].parts[part]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct PartRef {
    pub obstacle: usize,
    pub part: usize,
}

/// A part the automatic segmentation ([`crate::segment`]) proposed, waiting for the user to
/// accept or reject it. Pending proposals are part of the document's undo history (accepting
/// one is undone like any edit) but not of the scene: the topology, the planner and
/// [`SceneDoc::save`] never see them.
#[derive(Clone, Debug, PartialEq)]
pub struct Proposal {
    /// The obstacle whose mesh was segmented.
    pub source: String,
    /// The obstacle the part joins when accepted: `source`, or for a separate obstacle found
    /// in the same mesh a new obstacle without a mesh of this name, made by the first of its
    /// parts accepted.
    pub obstacle: String,
    pub spec: PartSpec,
    /// Root mean square and largest distance (m) of the scan's samples from the part's
    /// surface, and the distance 90 % of them are within (the max counts a sample whose
    /// normal points into the part, a folded triangle, as 5 cm off).
    pub rms: f64,
    pub q90: f64,
    pub max: f64,
}

impl Proposal {
    /// The part's name (`box1`, `cylinder2`, ...), as the undo labels say it.
    pub fn name(&self) -> &str {
        self.spec.name.as_deref().unwrap_or(&self.spec.shape)
    }
}

/// What undo restores: the editable half of the file, and the pending proposals.
#[derive(Clone, Debug, PartialEq)]
struct Snapshot {
    obstacles: Vec<ObstacleSpec>,
    query: QuerySpec,
    proposals: Vec<Proposal>,
    /// What the edit that replaced this state did ("move box1", ...), for the Undo menu.
    label: String,
}

/// An open scene file with its undo history.
pub struct SceneDoc {
    scene: Scene,
    /// Segmentation proposals not accepted or rejected yet.
    proposals: Vec<Proposal>,
    undo: Vec<Snapshot>,
    redo: Vec<Snapshot>,
    /// Bumped on every change (edits, undo, redo); consumers compare it to know when to
    /// recompute the topology.
    revision: u64,
    saved: Snapshot,
    /// The label of an edit that further edits with the same label fold into (a drag).
    open_group: Option<String>,
    /// Every text the file had before one of our saves. An edit that is undone and saved
    /// again writes the obstacle (or query value) back with the text it had, comments and
    /// layout included, not a fresh serialisation of it.
    texts: Vec<String>,
}

/// The size fields a shape uses, with defaults for a new part of that shape.
pub fn new_part(shape: &str, name: String, xyz: [f64; 3]) -> Result<PartSpec> {
    let (size, radius, length) = match shape {
        "box" => (Some([0.1, 0.1, 0.1]), None, None),
        "cylinder" => (None, Some(0.05), Some(0.2)),
        "sphere" => (None, Some(0.05), None),
        other => {
            return Err(Error::field(
                Path::new("<editor>"),
                "shape",
                other,
                "use box, cylinder or sphere",
            ))
        }
    };
    Ok(PartSpec {
        name: Some(name),
        shape: shape.into(),
        size,
        radius,
        length,
        xyz,
        rpy: [0.0; 3],
    })
}

fn part_label(p: &PartSpec, index: usize) -> String {
    p.name.clone().unwrap_or_else(|| index.to_string())
}

/// `stem` followed by the first number that no name in `taken` uses.
pub fn fresh_name(stem: &str, taken: &[String]) -> String {
    (1..)
        .map(|i| format!("{stem}{i}"))
        .find(|n| !taken.contains(n))
        .unwrap_or_else(|| stem.to_string())
}

impl SceneDoc {
    pub fn open(path: impl AsRef<Path>) -> Result<SceneDoc> {
        Ok(SceneDoc::new(Scene::load(path)?))
    }

    pub fn new(scene: Scene) -> SceneDoc {
        let saved = Snapshot {
            obstacles: scene.file.obstacles.clone(),
            query: scene.file.query.clone(),
            proposals: Vec::new(),
            label: String::new(),
        };
        SceneDoc {
            scene,
            proposals: Vec::new(),
            undo: Vec::new(),
            redo: Vec::new(),
            revision: 0,
            saved,
            open_group: None,
            texts: Vec::new(),
        }
    }

    /// The current, validated scene.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    pub fn path(&self) -> &Path {
        &self.scene.path
    }

    pub fn obstacles(&self) -> &[ObstacleSpec] {
        &self.scene.file.obstacles
    }

    pub fn obstacle_names(&self) -> Vec<String> {
        self.obstacles().iter().map(|o| o.name.clone()).collect()
    }

    pub fn part(&self, r: PartRef) -> Option<&PartSpec> {
        self.obstacles().get(r.obstacle)?.parts.get(r.part)
    }

    /// Index into [`Scene::parts`] (the collision and topology order) of a part reference.
    pub fn part_index(&self, r: PartRef) -> Option<usize> {
        self.scene
            .obstacles
            .get(r.obstacle)?
            .parts
            .get(r.part)
            .copied()
    }

    /// The reference of a [`Scene::parts`] index.
    pub fn part_ref(&self, index: usize) -> Option<PartRef> {
        let part = self.scene.parts.get(index)?;
        let o = &self.scene.obstacles[part.obstacle];
        Some(PartRef {
            obstacle: part.obstacle,
            part: o.parts.iter().position(|&i| i == index)?,
        })
    }

    pub fn revision(&self) -> u64 {
        self.revision
    }

    /// The pending segmentation proposals, in the order they were proposed.
    pub fn proposals(&self) -> &[Proposal] {
        &self.proposals
    }

    /// Unsaved changes? Pending proposals are not: the file never holds them.
    pub fn dirty(&self) -> bool {
        self.scene.file.obstacles != self.saved.obstacles
            || self.scene.file.query != self.saved.query
    }

    pub fn undo_label(&self) -> Option<&str> {
        self.undo.last().map(|s| s.label.as_str())
    }

    pub fn redo_label(&self) -> Option<&str> {
        self.redo.last().map(|s| s.label.as_str())
    }

    fn current(&self) -> Snapshot {
        Snapshot {
            obstacles: self.scene.file.obstacles.clone(),
            query: self.scene.file.query.clone(),
            proposals: self.proposals.clone(),
            label: String::new(),
        }
    }

    fn restore(&mut self, s: &Snapshot) -> Result<()> {
        self.scene = self.scene.with_obstacles(&s.obstacles, &s.query)?;
        self.proposals = s.proposals.clone();
        self.revision += 1;
        Ok(())
    }

    /// Applies `f` to a copy of the obstacles and query; keeps the result only when it
    /// validates. One undo step per call, except that consecutive calls with the same
    /// `label` between [`SceneDoc::end_group`]s fold into one (a drag is one step).
    pub fn edit(
        &mut self,
        label: &str,
        f: impl FnOnce(&mut Vec<ObstacleSpec>, &mut QuerySpec) -> Result<()>,
    ) -> Result<()> {
        self.change(label, |obstacles, query, _| f(obstacles, query))
    }

    /// [`SceneDoc::edit`] that may change the pending proposals too. Every change bumps the
    /// revision; the scene is validated (and rebuilt) only when the obstacles or the query
    /// changed.
    fn change(
        &mut self,
        label: &str,
        f: impl FnOnce(&mut Vec<ObstacleSpec>, &mut QuerySpec, &mut Vec<Proposal>) -> Result<()>,
    ) -> Result<()> {
        let mut obstacles = self.scene.file.obstacles.clone();
        let mut query = self.scene.file.query.clone();
        let mut proposals = self.proposals.clone();
        f(&mut obstacles, &mut query, &mut proposals)?;
        let same_scene = obstacles == self.scene.file.obstacles && query == self.scene.file.query;
        if same_scene && proposals == self.proposals {
            return Ok(());
        }
        let next = if same_scene {
            None
        } else {
            Some(self.scene.with_obstacles(&obstacles, &query)?)
        };
        if self.open_group.as_deref() != Some(label) {
            let mut prev = self.current();
            prev.label = label.to_string();
            self.undo.push(prev);
            self.open_group = Some(label.to_string());
        }
        self.redo.clear();
        if let Some(next) = next {
            self.scene = next;
        }
        self.proposals = proposals;
        self.revision += 1;
        Ok(())
    }

    /// Ends the current drag: the next edit is a new undo step even with the same label.
    pub fn end_group(&mut self) {
        self.open_group = None;
    }

    /// Undoes the last edit; returns its label.
    pub fn undo(&mut self) -> Option<String> {
        self.travel(true)
    }

    pub fn redo(&mut self) -> Option<String> {
        self.travel(false)
    }

    /// One step back (undo) or forward (redo): the state on top of that stack becomes the
    /// document and the current state goes onto the other stack, under the same label.
    fn travel(&mut self, back: bool) -> Option<String> {
        // undo takes from the undo stack and keeps the present on the redo stack; redo the reverse
        let target = self.history(back).pop()?;
        let mut now = self.current();
        now.label = target.label.clone();
        // a state on the stack was valid when it was pushed and the robot has not changed;
        // should it fail anyway, it stays where it was
        if self.restore(&target).is_err() {
            self.history(back).push(target);
            return None;
        }
        self.history(!back).push(now);
        self.open_group = None;
        Some(target.label)
    }

    /// The undo stack (`true`) or the redo stack.
    fn history(&mut self, undo: bool) -> &mut Vec<Snapshot> {
        if undo {
            &mut self.undo
        } else {
            &mut self.redo
        }
    }

    /// Adds a new part of `shape` at `xyz` to obstacle `obstacle`, or to a new obstacle when
    /// `None`. Returns where it went.
    pub fn add_part(
        &mut self,
        obstacle: Option<usize>,
        shape: &str,
        xyz: [f64; 3],
    ) -> Result<PartRef> {
        let mut out = PartRef {
            obstacle: 0,
            part: 0,
        };
        self.edit(&format!("add {shape}"), |obs, _| {
            let oi = match obstacle {
                Some(i) if i < obs.len() => i,
                Some(i) => return Err(no_obstacle(i)),
                None => {
                    let names: Vec<String> = obs.iter().map(|o| o.name.clone()).collect();
                    obs.push(ObstacleSpec {
                        name: fresh_name("obstacle", &names),
                        mesh: None,
                        parts: Vec::new(),
                    });
                    obs.len() - 1
                }
            };
            let taken: Vec<String> = obs[oi]
                .parts
                .iter()
                .enumerate()
                .map(|(i, p)| part_label(p, i))
                .collect();
            obs[oi]
                .parts
                .push(new_part(shape, fresh_name(shape, &taken), xyz)?);
            out = PartRef {
                obstacle: oi,
                part: obs[oi].parts.len() - 1,
            };
            Ok(())
        })?;
        self.end_group();
        Ok(out)
    }

    /// Replaces a part (the numeric fields and the gizmo end here). Edits with the same
    /// `label` fold into one undo step until [`SceneDoc::end_group`].
    pub fn set_part(&mut self, r: PartRef, label: &str, spec: PartSpec) -> Result<()> {
        self.edit(label, |obs, _| {
            let slot = obs
                .get_mut(r.obstacle)
                .and_then(|o| o.parts.get_mut(r.part))
                .ok_or_else(|| missing(r))?;
            *slot = spec;
            Ok(())
        })
    }

    /// Deletes parts; an obstacle left with neither parts nor a mesh goes too.
    pub fn delete_parts(&mut self, refs: &[PartRef]) -> Result<()> {
        let mut refs = refs.to_vec();
        refs.sort();
        refs.dedup();
        let label = if refs.len() == 1 {
            format!("delete {}", self.label_of(refs[0]))
        } else {
            format!("delete {} parts", refs.len())
        };
        self.edit(&label, |obs, _| {
            for r in refs.iter().rev() {
                let o = obs.get_mut(r.obstacle).ok_or_else(|| missing(*r))?;
                if r.part >= o.parts.len() {
                    return Err(missing(*r));
                }
                o.parts.remove(r.part);
            }
            obs.retain(|o| !o.parts.is_empty() || o.mesh.is_some());
            Ok(())
        })?;
        self.end_group();
        Ok(())
    }

    /// Copies parts into their obstacles, shifted by `offset`; returns the copies.
    pub fn duplicate(&mut self, refs: &[PartRef], offset: [f64; 3]) -> Result<Vec<PartRef>> {
        let mut out = Vec::new();
        self.edit("duplicate", |obs, _| {
            for r in refs {
                let o = obs.get_mut(r.obstacle).ok_or_else(|| missing(*r))?;
                let mut p = o.parts.get(r.part).cloned().ok_or_else(|| missing(*r))?;
                let taken: Vec<String> = o
                    .parts
                    .iter()
                    .enumerate()
                    .map(|(i, p)| part_label(p, i))
                    .collect();
                p.name = Some(fresh_name(
                    &format!("{}_copy", part_label(&p, r.part)),
                    &taken,
                ));
                for (x, d) in p.xyz.iter_mut().zip(offset) {
                    *x += d;
                }
                o.parts.push(p);
                out.push(PartRef {
                    obstacle: r.obstacle,
                    part: o.parts.len() - 1,
                });
            }
            Ok(())
        })?;
        self.end_group();
        Ok(out)
    }

    /// Moves parts into one new obstacle called `name` (a parent O_i of sub-obstacles o_ij).
    /// Obstacles left empty (and without a mesh) are removed. Returns the new obstacle's index.
    pub fn group(&mut self, refs: &[PartRef], name: &str) -> Result<usize> {
        let mut refs = refs.to_vec();
        refs.sort();
        refs.dedup();
        let mut index = 0;
        self.edit(&format!("group into {name}"), |obs, _| {
            if refs.is_empty() {
                return Err(Error::field(
                    Path::new("<editor>"),
                    "selection",
                    "[]",
                    "select the parts to group first",
                ));
            }
            let mut moved = Vec::new();
            for r in refs.iter().rev() {
                let o = obs.get_mut(r.obstacle).ok_or_else(|| missing(*r))?;
                if r.part >= o.parts.len() {
                    return Err(missing(*r));
                }
                moved.push(o.parts.remove(r.part));
            }
            moved.reverse();
            let mut taken = Vec::new();
            for p in &mut moved {
                let label = part_label(p, taken.len());
                let unique = if taken.contains(&label) {
                    fresh_name(&format!("{label}_"), &taken)
                } else {
                    label
                };
                taken.push(unique.clone());
                p.name = Some(unique);
            }
            obs.retain(|o| !o.parts.is_empty() || o.mesh.is_some());
            obs.push(ObstacleSpec {
                name: name.to_string(),
                mesh: None,
                parts: moved,
            });
            index = obs.len() - 1;
            Ok(())
        })?;
        self.end_group();
        Ok(index)
    }

    /// Moves a part straight towards its nearest neighbour until the two touch (overlapping
    /// by `overlap`, so the contact graph sees the contact). Returns the distance moved; 0
    /// when it already touches something or has no neighbour.
    pub fn snap(&mut self, r: PartRef, overlap: f64) -> Result<f64> {
        let index = self.part_index(r).ok_or_else(|| missing(r))?;
        let parts = &self.scene.parts;
        let shape_of = |i: usize| parts[i].primitive.placed_shape(&parts[i].pose);
        let Some((pose, shape)) = shape_of(index) else {
            return Ok(0.0);
        };
        let mut best: Option<(f32, glam::Vec3)> = None;
        for j in (0..parts.len()).filter(|&j| j != index) {
            let Some((pj, sj)) = shape_of(j) else {
                continue;
            };
            let Ok(cp) =
                parry3d::query::closest_points(&pose, shape.as_ref(), &pj, sj.as_ref(), f32::MAX)
            else {
                continue;
            };
            match cp {
                parry3d::query::ClosestPoints::Intersecting => return Ok(0.0),
                parry3d::query::ClosestPoints::WithinMargin(a, b) => {
                    let d = (b - a).length();
                    if best.is_none_or(|(bd, _)| d < bd) {
                        best = Some((d, b - a));
                    }
                }
                parry3d::query::ClosestPoints::Disjoint => {}
            }
        }
        let Some((d, gap)) = best else {
            return Ok(0.0);
        };
        if (d as f64) <= overlap * 0.5 {
            return Ok(0.0);
        }
        let step = gap * ((d + overlap as f32) / d);
        let mut spec = self.part(r).cloned().ok_or_else(|| missing(r))?;
        for k in 0..3 {
            spec.xyz[k] += step[k] as f64;
        }
        let label = format!("snap {}", self.label_of(r));
        self.set_part(r, &label, spec)?;
        self.end_group();
        Ok(d as f64 + overlap)
    }

    /// Renames a part (`obstacles[i].parts[j].name`); the loader's rules apply (unique in its
    /// obstacle, no '/', not empty).
    pub fn rename_part(&mut self, r: PartRef, name: &str) -> Result<()> {
        let label = format!("rename {}", self.label_of(r));
        self.edit(&label, |obs, _| {
            let p = obs
                .get_mut(r.obstacle)
                .and_then(|o| o.parts.get_mut(r.part))
                .ok_or_else(|| missing(r))?;
            p.name = Some(name.to_string());
            Ok(())
        })?;
        self.end_group();
        Ok(())
    }

    /// Renames an obstacle (unique among obstacles, no '/', not empty).
    pub fn rename_obstacle(&mut self, obstacle: usize, name: &str) -> Result<()> {
        let old = self
            .obstacles()
            .get(obstacle)
            .map(|o| o.name.clone())
            .unwrap_or_default();
        self.change(&format!("rename {old}"), |obs, _, proposals| {
            let o = obs.get_mut(obstacle).ok_or_else(|| no_obstacle(obstacle))?;
            o.name = name.to_string();
            // pending proposals follow their obstacle
            for p in proposals.iter_mut() {
                for n in [&mut p.source, &mut p.obstacle] {
                    if *n == old {
                        *n = name.to_string();
                    }
                }
            }
            Ok(())
        })?;
        self.end_group();
        Ok(())
    }

    /// Sets the query's start or goal.
    pub fn set_query(&mut self, start: Option<Vec<f64>>, goal: Option<Vec<f64>>) -> Result<()> {
        let label = match (&start, &goal) {
            (Some(_), None) => "set start",
            (None, Some(_)) => "set goal",
            _ => "set start and goal",
        };
        self.edit(label, |_, q| {
            if let Some(s) = start {
                q.start = s;
            }
            if let Some(g) = goal {
                q.goal = g;
            }
            Ok(())
        })?;
        self.end_group();
        Ok(())
    }

    /// Proposes the parts the segmentation found in obstacle `obstacle`'s mesh (`found[0]`
    /// is the mesh's own obstacle; further ones, separate obstacles in the same mesh, become
    /// new obstacles `NAME_1`, `NAME_2`, ... when their parts are accepted), replacing what
    /// was proposed for that mesh before. Each part is checked as the loader checks a part,
    /// so an accepted one never fails on its shape. One undo step, "auto-segment NAME";
    /// returns how many parts are pending from it.
    pub fn propose(&mut self, obstacle: usize, found: &[ProposedObstacle]) -> Result<usize> {
        let source = self
            .obstacles()
            .get(obstacle)
            .ok_or_else(|| no_obstacle(obstacle))?
            .name
            .clone();
        let mut taken = self.obstacle_names();
        taken.extend(
            self.proposals
                .iter()
                .filter(|p| p.source != source)
                .map(|p| p.obstacle.clone()),
        );
        let mut new = Vec::new();
        for (k, o) in found.iter().enumerate() {
            let target = if k == 0 {
                source.clone()
            } else {
                let name = fresh_name(&format!("{source}_"), &taken);
                taken.push(name.clone());
                name
            };
            for part in &o.parts {
                let field = format!("proposals[{}]", new.len());
                super::load::placed_part(self.path(), &field, &part.spec)?;
                new.push(Proposal {
                    source: source.clone(),
                    obstacle: target.clone(),
                    spec: part.spec.clone(),
                    rms: part.fit.rms,
                    q90: part.fit.q90,
                    max: part.fit.max,
                });
            }
        }
        let n = new.len();
        self.change(&format!("auto-segment {source}"), |_, _, proposals| {
            proposals.retain(|p| p.source != source);
            proposals.extend(new);
            Ok(())
        })?;
        self.end_group();
        Ok(n)
    }

    /// Accepts proposal `index`: it becomes a part of its obstacle (renamed `box3`, ... when
    /// its name is taken there by then). One undo step, "accept box1"; returns the new part.
    pub fn accept(&mut self, index: usize) -> Result<PartRef> {
        let name = self.proposal(index)?.name().to_string();
        let mut out = None;
        self.change(&format!("accept {name}"), |obs, _, proposals| {
            out = Some(place(obs, &proposals.remove(index))?);
            Ok(())
        })?;
        self.end_group();
        out.ok_or_else(|| no_proposal(index))
    }

    /// Accepts every pending proposal, in order. One undo step, "accept 4 proposals"; returns
    /// the new parts.
    pub fn accept_all(&mut self) -> Result<Vec<PartRef>> {
        let mut out = Vec::new();
        let label = format!("accept {}", count(self.proposals.len(), "proposal"));
        self.change(&label, |obs, _, proposals| {
            for p in proposals.drain(..) {
                out.push(place(obs, &p)?);
            }
            Ok(())
        })?;
        self.end_group();
        Ok(out)
    }

    /// Drops proposal `index`. One undo step, "reject box1".
    pub fn reject(&mut self, index: usize) -> Result<()> {
        let name = self.proposal(index)?.name().to_string();
        self.change(&format!("reject {name}"), |_, _, proposals| {
            proposals.remove(index);
            Ok(())
        })?;
        self.end_group();
        Ok(())
    }

    /// Drops every pending proposal. One undo step, "reject 4 proposals".
    pub fn reject_all(&mut self) -> Result<()> {
        let label = format!("reject {}", count(self.proposals.len(), "proposal"));
        self.change(&label, |_, _, proposals| {
            proposals.clear();
            Ok(())
        })?;
        self.end_group();
        Ok(())
    }

    fn proposal(&self, index: usize) -> Result<&Proposal> {
        self.proposals.get(index).ok_or_else(|| no_proposal(index))
    }

    /// `obstacle/part`, as the topology names it.
    pub fn label_of(&self, r: PartRef) -> String {
        match (self.obstacles().get(r.obstacle), self.part(r)) {
            (Some(o), Some(p)) => format!("{}/{}", o.name, part_label(p, r.part)),
            _ => format!("obstacles[{}].parts[{}]", r.obstacle, r.part),
        }
    }

    /// Writes the file atomically (a temporary file in the same folder, then a rename), so a
    /// crash mid-write never leaves half a scene. Only `obstacles` and `query` are rewritten;
    /// comments, layout and every other table stay as the user wrote them, and obstacles that
    /// did not change keep their original text.
    pub fn save(&mut self) -> Result<()> {
        let path = self.scene.path.clone();
        let text =
            std::fs::read_to_string(&path).map_err(|e| Error::io(&path, "cannot read scene", e))?;
        if !self.texts.contains(&text) {
            self.texts.push(text.clone());
        }
        let out = rewrite(
            &path,
            &text,
            &self.texts,
            &self.scene.file.obstacles,
            &self.scene.file.query,
        )?;
        write_atomically(&path, &out)?;
        self.saved = self.current();
        Ok(())
    }
}

/// `1 proposal`, `4 proposals`.
fn count(n: usize, noun: &str) -> String {
    format!("{n} {noun}{}", if n == 1 { "" } else { "s" })
}

/// Puts an accepted proposal into its obstacle (made when it is a new one), under a fresh
/// name when its own is taken there.
fn place(obs: &mut Vec<ObstacleSpec>, p: &Proposal) -> Result<PartRef> {
    let oi = match obs.iter().position(|o| o.name == p.obstacle) {
        Some(i) => i,
        None if p.obstacle != p.source => {
            obs.push(ObstacleSpec {
                name: p.obstacle.clone(),
                mesh: None,
                parts: Vec::new(),
            });
            obs.len() - 1
        }
        None => {
            return Err(Error::field(
                Path::new("<editor>"),
                "proposal",
                &p.source,
                "the obstacle it was proposed for is gone",
            ))
        }
    };
    let o = &mut obs[oi];
    let taken: Vec<String> = o
        .parts
        .iter()
        .enumerate()
        .map(|(i, q)| part_label(q, i))
        .collect();
    let mut spec = p.spec.clone();
    if taken.contains(&part_label(&spec, o.parts.len())) {
        spec.name = Some(fresh_name(&spec.shape, &taken));
    }
    o.parts.push(spec);
    Ok(PartRef {
        obstacle: oi,
        part: o.parts.len() - 1,
    })
}

fn no_obstacle(obstacle: usize) -> Error {
    Error::field(
        Path::new("<editor>"),
        "obstacle",
        obstacle,
        "no such obstacle",
    )
}

fn no_proposal(index: usize) -> Error {
    Error::field(
        Path::new("<editor>"),
        format!("proposals[{index}]"),
        "missing",
        "no such proposal",
    )
}

fn missing(r: PartRef) -> Error {
    Error::field(
        Path::new("<editor>"),
        format!("obstacles[{}].parts[{}]", r.obstacle, r.part),
        "missing",
        "no such part",
    )
}

/// The scene text with new obstacles and query, everything else untouched. An obstacle
/// or query value that equals one in `text` keeps that text; failing that, one that equals
/// one in an earlier text of the file (`earlier`, e.g. before an edit that was undone)
/// gets that text back; only a new one is serialised fresh.
pub fn rewrite(
    path: &Path,
    text: &str,
    earlier: &[String],
    obstacles: &[ObstacleSpec],
    query: &QuerySpec,
) -> Result<String> {
    let syntax = |e: &dyn std::fmt::Display| Error::Syntax {
        path: path.to_path_buf(),
        message: e.to_string().trim_end().to_string(),
    };
    let mut doc: toml_edit::DocumentMut = text.parse().map_err(|e| syntax(&e))?;
    let (old, old_tables) = obstacle_tables(&doc, text);
    // the earlier texts, newest first; one that no longer parses is skipped
    let earlier: Vec<(toml_edit::DocumentMut, &str)> = earlier
        .iter()
        .rev()
        .filter_map(|t| Some((t.parse().ok()?, t.as_str())))
        .collect();
    let earlier_tables: Vec<(ObstacleSpec, toml_edit::Table)> = earlier
        .iter()
        .flat_map(|(d, t)| {
            let (specs, tables) = obstacle_tables(d, t);
            specs.into_iter().zip(tables)
        })
        .collect();

    #[derive(serde::Serialize)]
    struct Wrapper<'a> {
        obstacles: &'a [ObstacleSpec],
    }
    let fresh: toml_edit::DocumentMut = toml::to_string(&Wrapper { obstacles })
        .map_err(|e| syntax(&e))?
        .parse()
        .map_err(|e| syntax(&e))?;
    let fresh_tables: Vec<toml_edit::Table> = fresh
        .get("obstacles")
        .and_then(|i| i.as_array_of_tables())
        .map(|a| a.iter().cloned().collect())
        .unwrap_or_default();
    let mut array = toml_edit::ArrayOfTables::new();
    // an unchanged obstacle keeps its original text (comments included); matching in order
    // keeps the kept tables' positions increasing, so the printed order is the array's
    let mut next_old = 0;
    for (i, new) in obstacles.iter().enumerate() {
        let kept = (next_old..old.len().min(old_tables.len())).find(|&j| old[j] == *new);
        match kept {
            Some(j) => {
                array.push(old_tables[j].clone());
                next_old = j + 1;
            }
            None => match earlier_tables.iter().find(|(spec, _)| spec == new) {
                Some((_, t)) => array.push(t.clone()),
                None => {
                    // a fresh table keeps what stood above the one it replaces (the blank
                    // line, the user's comment); a new one gets a blank line
                    let mut t = fresh_tables[i].clone();
                    match old_tables.get(i).and_then(|o| o.decor().prefix()) {
                        Some(prefix) => t.decor_mut().set_prefix(prefix.clone()),
                        None => t.decor_mut().set_prefix("\n"),
                    }
                    array.push(t)
                }
            },
        }
    }
    if obstacles.is_empty() {
        doc.remove("obstacles");
    } else {
        doc.insert("obstacles", toml_edit::Item::ArrayOfTables(array));
    }
    let floats = |i: &toml_edit::Item| -> Option<Vec<f64>> {
        i.as_array()
            .map(|a| a.iter().map(|v| v.as_float()).collect::<Option<Vec<_>>>())?
    };
    let values = |key: &str, q: &[f64]| {
        // the value as an earlier text wrote it, else fresh
        let old = earlier.iter().find_map(|(d, _)| {
            let item = d.get("query")?.as_table_like()?.get(key)?;
            (floats(item).as_deref() == Some(q)).then(|| item.clone())
        });
        old.unwrap_or_else(|| {
            let mut a = toml_edit::Array::new();
            for v in q {
                a.push(*v);
            }
            toml_edit::value(a)
        })
    };
    match doc.get_mut("query").and_then(|i| i.as_table_like_mut()) {
        Some(t) => {
            for (key, q) in [("start", &query.start), ("goal", &query.goal)] {
                let unchanged = t.get(key).and_then(floats).is_some_and(|old| old == *q);
                if !unchanged {
                    // in place, so the key keeps its decor (the user's comment above it)
                    match t.get_mut(key) {
                        Some(item) => *item = values(key, q),
                        None => {
                            t.insert(key, values(key, q));
                        }
                    }
                }
            }
        }
        None => {
            let mut t = toml_edit::Table::new();
            t.insert("start", values("start", &query.start));
            t.insert("goal", values("goal", &query.goal));
            doc.insert("query", toml_edit::Item::Table(t));
        }
    }
    // tables print in the order of their document positions; the copied-in tables carry
    // positions from another text, so number every table again in key order (which is the
    // file's order for everything that was there)
    let mut next = 0;
    renumber(doc.as_table_mut(), &mut next);
    Ok(doc.to_string())
}

/// The obstacles of a scene text, as specs and as the document's tables, index for index
/// (empty where the text does not load as a scene).
fn obstacle_tables(
    doc: &toml_edit::DocumentMut,
    text: &str,
) -> (Vec<ObstacleSpec>, Vec<toml_edit::Table>) {
    let specs: Vec<ObstacleSpec> = toml::from_str::<super::SceneFile>(text)
        .map(|f| f.obstacles)
        .unwrap_or_default();
    let tables: Vec<toml_edit::Table> = doc
        .get("obstacles")
        .and_then(|i| i.as_array_of_tables())
        .map(|a| a.iter().cloned().collect())
        .unwrap_or_default();
    (specs, tables)
}

fn renumber(t: &mut toml_edit::Table, next: &mut usize) {
    t.set_position(*next);
    *next += 1;
    for (_, item) in t.iter_mut() {
        match item {
            toml_edit::Item::Table(sub) => renumber(sub, next),
            toml_edit::Item::ArrayOfTables(a) => {
                for sub in a.iter_mut() {
                    renumber(sub, next);
                }
            }
            _ => {}
        }
    }
}

/// Temp file in the same folder (same file system), flushed, then renamed over `path`.
pub fn write_atomically(path: &Path, text: &str) -> Result<()> {
    use std::io::Write;
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty());
    let dir = dir.unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_else(|| "scene.toml".into());
    let tmp: PathBuf = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let result = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(text.as_bytes())?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::io(path, "cannot save scene", e));
    }
    Ok(())
}

/// The part hit first by the ray `origin + t dir` (t >= 0), as a [`Scene::parts`] index with
/// its distance along the ray: the viewer's click to select.
pub fn pick(scene: &Scene, origin: [f64; 3], dir: [f64; 3]) -> Option<(usize, f64)> {
    let ray = parry3d::query::Ray::new(
        glam::Vec3::new(origin[0] as f32, origin[1] as f32, origin[2] as f32),
        glam::Vec3::new(dir[0] as f32, dir[1] as f32, dir[2] as f32).normalize_or_zero(),
    );
    scene
        .parts
        .iter()
        .enumerate()
        .filter_map(|(i, p)| {
            let (pose, shape) = p.primitive.placed_shape(&p.pose)?;
            let t = shape.cast_ray(&pose, &ray, f32::MAX, true)?;
            Some((i, t as f64))
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::segment::fit::{Fit, Shape};
    use crate::segment::ProposedPart;
    use nalgebra::Rotation3;

    /// The window scene copied into a temporary folder (its URDF path made absolute), so
    /// saving cannot touch the bundled file.
    fn window_copy() -> (tempfile::TempDir, PathBuf) {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(root.join("scenes/window.toml")).unwrap();
        let urdf = root.join("assets/robots/ur5e.urdf");
        let text = text.replace("../assets/robots/ur5e.urdf", &urdf.to_string_lossy());
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("window.toml");
        std::fs::write(&path, text).unwrap();
        (dir, path)
    }

    /// The segmentation tutorial (one obstacle `gate`: a scanned mesh, no parts) copied into
    /// a temporary folder with its robot and mesh paths made absolute.
    fn segment_copy() -> (tempfile::TempDir, PathBuf) {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(root.join("scenes/segment.toml")).unwrap();
        let assets = root.join("assets");
        let text = text.replace("\"../assets", &format!("\"{}", assets.display()));
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("segment.toml");
        std::fs::write(&path, text).unwrap();
        (dir, path)
    }

    /// A proposed box as the segmenter writes it, with a made-up fit.
    fn proposed_box(name: &str, xyz: [f64; 3], size: [f64; 3]) -> ProposedPart {
        ProposedPart {
            spec: PartSpec {
                name: Some(name.into()),
                shape: "box".into(),
                size: Some(size),
                radius: None,
                length: None,
                xyz,
                rpy: [0.0; 3],
            },
            fit: Fit {
                shape: Shape::Box {
                    center: xyz.into(),
                    rotation: Rotation3::identity(),
                    size,
                },
                rms: 0.0008,
                max: 0.0021,
                trimmed: 0.0007,
                q90: 0.0015,
            },
            area: 0.1,
        }
    }

    fn proposed_sphere(name: &str, xyz: [f64; 3], radius: f64) -> ProposedPart {
        ProposedPart {
            spec: PartSpec {
                name: Some(name.into()),
                shape: "sphere".into(),
                size: None,
                radius: Some(radius),
                length: None,
                xyz,
                rpy: [0.0; 3],
            },
            fit: Fit {
                shape: Shape::Sphere {
                    center: xyz.into(),
                    radius,
                },
                rms: 0.0012,
                max: 0.0035,
                trimmed: 0.001,
                q90: 0.002,
            },
            area: 0.03,
        }
    }

    fn found_obstacle(parts: Vec<ProposedPart>) -> ProposedObstacle {
        ProposedObstacle {
            parts,
            triangles: 100,
            pieces: 8,
        }
    }

    /// What the scan of the gate holds: its four bars (the window scene's) and, apart from
    /// them in the same mesh, a ball.
    fn gate_found() -> Vec<ProposedObstacle> {
        vec![
            found_obstacle(vec![
                proposed_box("box1", [0.55, 0.0, 0.675], [0.05, 0.5, 0.05]),
                proposed_box("box2", [0.55, 0.0, 0.225], [0.05, 0.5, 0.05]),
                proposed_box("box3", [0.55, 0.225, 0.45], [0.05, 0.05, 0.4]),
                proposed_box("box4", [0.55, -0.225, 0.45], [0.05, 0.05, 0.4]),
            ]),
            found_obstacle(vec![proposed_sphere("sphere1", [0.0, 0.6, 0.2], 0.05)]),
        ]
    }

    fn specs(found: &[ProposedObstacle], k: usize) -> Vec<PartSpec> {
        found[k].parts.iter().map(|p| p.spec.clone()).collect()
    }

    fn names(doc: &SceneDoc) -> Vec<&str> {
        doc.proposals().iter().map(|p| p.name()).collect()
    }

    #[test]
    fn accepting_all_proposals_is_one_step_that_undo_and_redo_restore_exactly() {
        let (_d, path) = segment_copy();
        let mut doc = SceneDoc::open(&path).unwrap();
        let found = gate_found();
        let empty = doc.obstacles().to_vec();
        assert_eq!(empty[0].parts.len(), 0);
        assert_eq!(doc.propose(0, &found).unwrap(), 5);
        assert_eq!(doc.undo_label(), Some("auto-segment gate"));
        assert_eq!(doc.revision(), 1);
        assert_eq!(
            doc.proposals()[0],
            Proposal {
                source: "gate".into(),
                obstacle: "gate".into(),
                spec: found[0].parts[0].spec.clone(),
                rms: 0.0008,
                q90: 0.0015,
                max: 0.0021,
            }
        );
        // the ball found apart from the gate goes to a new obstacle of its own
        assert_eq!(doc.proposals()[4].obstacle, "gate_1");
        // proposals are not in the scene, and not unsaved changes to the file
        assert_eq!(doc.obstacles(), empty.as_slice());
        assert!(doc.scene().parts.is_empty());
        assert!(!doc.dirty());
        let proposed = doc.proposals().to_vec();

        let refs = doc.accept_all().unwrap();
        assert_eq!(doc.undo_label(), Some("accept 5 proposals"));
        assert_eq!(doc.revision(), 2);
        let at = |obstacle, part| PartRef { obstacle, part };
        assert_eq!(
            refs,
            [at(0, 0), at(0, 1), at(0, 2), at(0, 3), at(1, 0)].to_vec()
        );
        let accepted = doc.obstacles().to_vec();
        assert_eq!(accepted.len(), 2);
        assert_eq!(accepted[0].name, "gate");
        assert_eq!(accepted[0].mesh, empty[0].mesh);
        assert_eq!(accepted[0].parts, specs(&found, 0));
        assert_eq!(
            accepted[1],
            ObstacleSpec {
                name: "gate_1".into(),
                mesh: None,
                parts: specs(&found, 1),
            }
        );
        let parts: Vec<&str> = doc.scene().parts.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(
            parts,
            [
                "gate/box1",
                "gate/box2",
                "gate/box3",
                "gate/box4",
                "gate_1/sphere1"
            ]
        );
        assert!(doc.proposals().is_empty());
        assert!(doc.dirty());

        // one step back: the exact obstacles before, and the proposals pending again
        assert_eq!(doc.undo().as_deref(), Some("accept 5 proposals"));
        assert_eq!(doc.obstacles(), empty.as_slice());
        assert!(doc.scene().parts.is_empty());
        assert_eq!(doc.proposals(), proposed.as_slice());
        assert_eq!(doc.undo_label(), Some("auto-segment gate"));
        assert_eq!(doc.redo().as_deref(), Some("accept 5 proposals"));
        assert_eq!(doc.obstacles(), accepted.as_slice());
        assert_eq!(doc.scene().parts.len(), 5);
        assert!(doc.proposals().is_empty());
        // and further back, before the segmentation: nothing proposed
        doc.undo();
        assert_eq!(doc.undo().as_deref(), Some("auto-segment gate"));
        assert!(doc.proposals().is_empty());
        assert!(doc.undo_label().is_none());
    }

    #[test]
    fn accepting_or_rejecting_one_proposal_is_one_step() {
        let (_d, path) = segment_copy();
        let mut doc = SceneDoc::open(&path).unwrap();
        let found = gate_found();
        doc.propose(0, &found).unwrap();
        let proposed = doc.proposals().to_vec();

        let r = doc.accept(1).unwrap();
        assert_eq!(
            r,
            PartRef {
                obstacle: 0,
                part: 0
            }
        );
        assert_eq!(doc.undo_label(), Some("accept box2"));
        assert_eq!(doc.obstacles()[0].parts, [found[0].parts[1].spec.clone()]);
        assert_eq!(doc.scene().parts[0].name, "gate/box2");
        assert_eq!(names(&doc), ["box1", "box3", "box4", "sphere1"]);
        let after_accept = doc.obstacles().to_vec();

        // a rejected proposal leaves the scene as it is, and undo brings it back in its place
        doc.reject(1).unwrap();
        assert_eq!(doc.undo_label(), Some("reject box3"));
        assert_eq!(names(&doc), ["box1", "box4", "sphere1"]);
        assert_eq!(doc.obstacles(), after_accept.as_slice());
        assert_eq!(doc.undo().as_deref(), Some("reject box3"));
        assert_eq!(names(&doc), ["box1", "box3", "box4", "sphere1"]);
        assert_eq!(doc.proposals()[1], proposed[2]);
        assert_eq!(doc.redo().as_deref(), Some("reject box3"));
        assert_eq!(names(&doc), ["box1", "box4", "sphere1"]);
        assert_eq!(doc.undo().as_deref(), Some("reject box3"));
        assert_eq!(doc.undo().as_deref(), Some("accept box2"));
        assert_eq!(doc.proposals(), proposed.as_slice());
        assert!(doc.obstacles()[0].parts.is_empty());
        doc.redo();

        // a name taken in the obstacle by then: the accepted part gets a fresh one
        let added = doc.add_part(Some(0), "box", [0.0, 0.0, 1.0]).unwrap();
        assert_eq!(doc.part(added).unwrap().name.as_deref(), Some("box1"));
        let r = doc.accept(0).unwrap();
        assert_eq!(doc.undo_label(), Some("accept box1"));
        let spec = doc.part(r).unwrap();
        assert_eq!(spec.name.as_deref(), Some("box3"));
        assert_eq!(spec.xyz, [0.55, 0.0, 0.675]);
        // the ball makes its obstacle; reject_all drops the rest
        let r = doc.accept(2).unwrap();
        assert_eq!(doc.obstacles()[r.obstacle].name, "gate_1");
        assert_eq!(doc.scene().parts.last().unwrap().name, "gate_1/sphere1");
        doc.reject_all().unwrap();
        assert_eq!(doc.undo_label(), Some("reject 2 proposals"));
        assert!(doc.proposals().is_empty());
        assert!(doc.reject(0).is_err());
        assert!(doc.accept(0).is_err());
    }

    #[test]
    fn save_writes_accepted_parts_never_proposals_and_keeps_the_comments() {
        let (_d, path) = segment_copy();
        let text0 = std::fs::read_to_string(&path).unwrap();
        let mut doc = SceneDoc::open(&path).unwrap();
        doc.propose(0, &gate_found()).unwrap();
        doc.save().unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), text0);
        doc.accept_all().unwrap();
        doc.save().unwrap();
        assert!(!doc.dirty());
        let text = std::fs::read_to_string(&path).unwrap();
        for c in [
            "# The segmentation tutorial: a scanned window frame",
            "# the same query as scenes/window.toml",
        ] {
            assert!(text.contains(c), "{c} lost in {text}");
        }
        let saved = Scene::load(&path).unwrap();
        assert_eq!(saved.file.obstacles, doc.obstacles());
        assert_eq!(saved.file.obstacles[0].parts, specs(&gate_found(), 0));
        assert_eq!(saved.parts.len(), 5);
        assert_eq!(saved.file.query, doc.scene().file.query);
    }

    #[test]
    fn proposals_are_checked_replaced_per_mesh_and_follow_a_rename() {
        let (_d, path) = segment_copy();
        let mut doc = SceneDoc::open(&path).unwrap();
        let mut bad = gate_found();
        bad[0].parts[2].spec.size = Some([0.05, 0.0, 0.4]);
        let e = doc.propose(0, &bad).unwrap_err().to_string();
        assert!(e.contains("proposals[2].size[1]"), "{e}");
        assert!(e.contains("> 0"), "{e}");
        assert!(doc.proposals().is_empty());
        assert!(doc.undo_label().is_none());
        assert_eq!(doc.revision(), 0);
        assert!(doc.propose(3, &gate_found()).is_err());

        // segmenting the mesh again replaces what was proposed for it
        doc.propose(0, &gate_found()).unwrap();
        let mut fewer = gate_found();
        fewer.truncate(1);
        fewer[0].parts.truncate(2);
        assert_eq!(doc.propose(0, &fewer).unwrap(), 2);
        assert_eq!(names(&doc), ["box1", "box2"]);
        assert_eq!(doc.undo().as_deref(), Some("auto-segment gate"));
        assert_eq!(doc.proposals().len(), 5);

        // renaming the obstacle takes its proposals along
        doc.rename_obstacle(0, "scan").unwrap();
        assert!(doc.proposals()[..4].iter().all(|p| p.obstacle == "scan"));
        assert!(doc.proposals().iter().all(|p| p.source == "scan"));
        doc.accept_all().unwrap();
        assert_eq!(doc.obstacles()[0].name, "scan");
        assert_eq!(doc.obstacles()[0].parts.len(), 4);
        assert_eq!(doc.obstacles()[1].name, "gate_1");
    }

    #[test]
    fn add_undo_redo_and_dirty() {
        let (_d, path) = window_copy();
        let mut doc = SceneDoc::open(&path).unwrap();
        assert!(!doc.dirty());
        assert_eq!(doc.scene().parts.len(), 4);
        let r = doc.add_part(Some(0), "box", [0.3, 0.3, 0.3]).unwrap();
        assert_eq!(
            r,
            PartRef {
                obstacle: 0,
                part: 4
            }
        );
        assert_eq!(doc.scene().parts.len(), 5);
        assert_eq!(doc.scene().parts[4].name, "frame/box1");
        assert!(doc.dirty());
        let r2 = doc.add_part(None, "sphere", [0.0, 0.5, 0.2]).unwrap();
        assert_eq!(
            r2,
            PartRef {
                obstacle: 1,
                part: 0
            }
        );
        assert_eq!(doc.obstacles()[1].name, "obstacle1");
        assert_eq!(doc.undo().as_deref(), Some("add sphere"));
        assert_eq!(doc.obstacles().len(), 1);
        assert_eq!(doc.undo().as_deref(), Some("add box"));
        assert_eq!(doc.scene().parts.len(), 4);
        assert!(!doc.dirty());
        assert!(doc.undo().is_none());
        assert_eq!(doc.redo().as_deref(), Some("add box"));
        assert_eq!(doc.scene().parts.len(), 5);
        // a new edit drops the redo branch
        doc.delete_parts(&[r]).unwrap();
        assert!(doc.redo_label().is_none());
        assert_eq!(doc.scene().parts.len(), 4);
    }

    /// One edit kind of the table below: what it does to the window scene, after `setup`.
    struct Case {
        label: &'static str,
        setup: fn(&mut SceneDoc),
        edit: fn(&mut SceneDoc),
    }

    const TOP: PartRef = PartRef {
        obstacle: 0,
        part: 0,
    };
    const LEFT: PartRef = PartRef {
        obstacle: 0,
        part: 2,
    };

    /// A gizmo drag: three `set_part` calls under one label, then the drag ends.
    fn drag(doc: &mut SceneDoc, label: &str, f: fn(&mut PartSpec, f64)) {
        for k in 1..=3 {
            let mut p = doc.part(LEFT).unwrap().clone();
            f(&mut p, k as f64);
            doc.set_part(LEFT, label, p).unwrap();
        }
        doc.end_group();
    }

    fn cases() -> Vec<Case> {
        fn none(_: &mut SceneDoc) {}
        fn cube_above(doc: &mut SceneDoc) {
            doc.add_part(Some(0), "box", [0.55, 0.0, 0.95]).unwrap();
        }
        // a box for the frame and, as if found apart in the same mesh, a sphere
        fn proposed(doc: &mut SceneDoc) {
            let found = [
                found_obstacle(vec![proposed_box("box1", [0.3, 0.3, 0.3], [0.1; 3])]),
                found_obstacle(vec![proposed_sphere("sphere1", [0.0, 0.6, 0.2], 0.05)]),
            ];
            assert_eq!(doc.propose(0, &found).unwrap(), 2);
        }
        vec![
            Case {
                label: "add box",
                setup: none,
                edit: |d| {
                    d.add_part(Some(0), "box", [0.3, 0.3, 0.3]).unwrap();
                },
            },
            Case {
                label: "add sphere",
                setup: none,
                edit: |d| {
                    d.add_part(None, "sphere", [0.0, 0.6, 0.2]).unwrap();
                },
            },
            Case {
                label: "edit frame/top",
                setup: none,
                edit: |d| {
                    let mut p = d.part(TOP).unwrap().clone();
                    p.size = Some([0.05, 0.6, 0.05]);
                    d.set_part(TOP, "edit frame/top", p).unwrap();
                    d.end_group();
                },
            },
            Case {
                label: "move frame/left",
                setup: none,
                edit: |d| drag(d, "move frame/left", |p, k| p.xyz[2] = 0.45 + 0.01 * k),
            },
            Case {
                label: "scale frame/left",
                setup: none,
                edit: |d| {
                    drag(d, "scale frame/left", |p, k| {
                        p.size = Some([0.05, 0.05 + 0.01 * k, 0.4])
                    })
                },
            },
            Case {
                label: "rotate frame/left",
                setup: none,
                edit: |d| drag(d, "rotate frame/left", |p, k| p.rpy[2] = 0.1 * k),
            },
            Case {
                label: "delete frame/left",
                setup: none,
                edit: |d| d.delete_parts(&[LEFT]).unwrap(),
            },
            Case {
                label: "delete 2 parts",
                // deleting every part of the added obstacle removes the obstacle too
                setup: |d| {
                    d.add_part(None, "sphere", [0.0, 0.6, 0.2]).unwrap();
                    d.add_part(Some(1), "box", [0.0, 0.8, 0.2]).unwrap();
                },
                edit: |d| {
                    let a = PartRef {
                        obstacle: 1,
                        part: 0,
                    };
                    let b = PartRef { part: 1, ..a };
                    d.delete_parts(&[a, b]).unwrap();
                    assert_eq!(d.obstacles().len(), 1);
                },
            },
            Case {
                label: "duplicate",
                setup: none,
                edit: |d| {
                    let out = d.duplicate(&[TOP, LEFT], [0.0, 0.0, 0.8]).unwrap();
                    assert_eq!(out.len(), 2);
                },
            },
            Case {
                label: "group into pair",
                setup: none,
                edit: |d| {
                    d.group(&[TOP, LEFT], "pair").unwrap();
                },
            },
            Case {
                label: "snap frame/box1",
                setup: cube_above,
                edit: |d| {
                    let r = PartRef {
                        obstacle: 0,
                        part: 4,
                    };
                    assert!(d.snap(r, 1e-3).unwrap() > 0.1);
                },
            },
            Case {
                label: "rename frame/top",
                setup: none,
                edit: |d| d.rename_part(TOP, "lintel").unwrap(),
            },
            Case {
                label: "rename frame",
                setup: none,
                edit: |d| d.rename_obstacle(0, "window_frame").unwrap(),
            },
            Case {
                label: "set start",
                setup: none,
                edit: |d| {
                    let mut s = d.scene().file.query.start.clone();
                    s[0] += 0.05;
                    d.set_query(Some(s), None).unwrap();
                },
            },
            Case {
                label: "set goal",
                setup: none,
                edit: |d| {
                    let mut g = d.scene().file.query.goal.clone();
                    g[5] += 0.1;
                    d.set_query(None, Some(g)).unwrap();
                },
            },
            Case {
                label: "set start and goal",
                setup: none,
                edit: |d| {
                    let (mut s, mut g) = (
                        d.scene().file.query.start.clone(),
                        d.scene().file.query.goal.clone(),
                    );
                    s[5] -= 0.1;
                    g[0] += 0.02;
                    d.set_query(Some(s), Some(g)).unwrap();
                },
            },
            Case {
                label: "accept box1",
                setup: proposed,
                edit: |d| {
                    d.accept(0).unwrap();
                },
            },
            Case {
                label: "accept 2 proposals",
                setup: proposed,
                edit: |d| {
                    d.accept_all().unwrap();
                    assert_eq!(d.obstacles()[1].name, "frame_1");
                },
            },
        ]
    }

    /// Every edit kind of the document is one undo step under its label; undo gives back the
    /// exact previous scene (obstacles, query, the loaded parts) and saves to the exact
    /// previous text; redo gives back the edited scene and text.
    #[test]
    fn every_edit_kind_undoes_and_redoes_to_the_exact_scene_and_text() {
        for case in cases() {
            let (_d, path) = window_copy();
            let mut doc = SceneDoc::open(&path).unwrap();
            (case.setup)(&mut doc);
            doc.save().unwrap();
            let text0 = std::fs::read_to_string(&path).unwrap();
            let label0 = doc.undo_label().map(String::from);
            let obstacles0 = doc.obstacles().to_vec();
            let query0 = doc.scene().file.query.clone();
            let parts0 = format!("{:?}", doc.scene().parts);
            (case.edit)(&mut doc);
            let l = case.label;
            assert_eq!(doc.undo_label(), Some(l), "{l}");
            assert!(doc.dirty(), "{l}");
            let obstacles1 = doc.obstacles().to_vec();
            let query1 = doc.scene().file.query.clone();
            let parts1 = format!("{:?}", doc.scene().parts);
            assert!(
                obstacles1 != obstacles0 || query1 != query0,
                "{l} changed nothing"
            );
            doc.save().unwrap();
            let text1 = std::fs::read_to_string(&path).unwrap();
            assert_ne!(text1, text0, "{l}");
            // the user's comments survive the edit itself
            for c in [
                "# held 0.05 m off the end",
                "# rod held sideways",
                "# rod pushed",
            ] {
                assert!(text1.contains(c), "{l}: {c} lost in {text1}");
            }

            assert_eq!(doc.undo().as_deref(), Some(l));
            assert_eq!(doc.undo_label().map(String::from), label0, "{l}: one step");
            assert_eq!(doc.redo_label(), Some(l));
            assert_eq!(doc.obstacles(), obstacles0.as_slice(), "{l}");
            assert_eq!(doc.scene().file.query, query0, "{l}");
            assert_eq!(format!("{:?}", doc.scene().parts), parts0, "{l}");
            doc.save().unwrap();
            assert_eq!(std::fs::read_to_string(&path).unwrap(), text0, "{l}");
            assert_eq!(Scene::load(&path).unwrap().file.obstacles, obstacles0);

            assert_eq!(doc.redo().as_deref(), Some(l));
            assert!(doc.redo_label().is_none());
            assert_eq!(doc.obstacles(), obstacles1.as_slice(), "{l}");
            assert_eq!(doc.scene().file.query, query1, "{l}");
            assert_eq!(format!("{:?}", doc.scene().parts), parts1, "{l}");
            doc.save().unwrap();
            assert_eq!(std::fs::read_to_string(&path).unwrap(), text1, "{l}");
        }
    }

    #[test]
    fn invalid_edit_is_refused_and_changes_nothing() {
        let (_d, path) = window_copy();
        let mut doc = SceneDoc::open(&path).unwrap();
        let r = PartRef {
            obstacle: 0,
            part: 0,
        };
        let mut p = doc.part(r).unwrap().clone();
        p.size = Some([0.05, 0.0, 0.05]);
        let err = doc.set_part(r, "resize top", p).unwrap_err().to_string();
        assert!(err.contains("obstacles[0].parts[0].size[1]"), "{err}");
        assert!(err.contains("> 0"), "{err}");
        assert_eq!(doc.part(r).unwrap().size, Some([0.05, 0.5, 0.05]));
        assert!(doc.undo_label().is_none());
        let mut p = doc.part(r).unwrap().clone();
        p.xyz[0] = f64::NAN;
        assert!(doc.set_part(r, "move top", p).is_err());
        assert_eq!(doc.revision(), 0);
    }

    #[test]
    fn a_drag_is_one_undo_step() {
        let (_d, path) = window_copy();
        let mut doc = SceneDoc::open(&path).unwrap();
        let r = PartRef {
            obstacle: 0,
            part: 1,
        };
        for dz in [0.01, 0.02, 0.03] {
            let mut p = doc.part(r).unwrap().clone();
            p.xyz[2] = 0.225 + dz;
            doc.set_part(r, "move bottom", p).unwrap();
        }
        doc.end_group();
        let mut p = doc.part(r).unwrap().clone();
        p.xyz[2] = 0.3;
        doc.set_part(r, "move bottom", p).unwrap();
        assert_eq!(doc.revision(), 4);
        doc.undo();
        assert!((doc.part(r).unwrap().xyz[2] - 0.255).abs() < 1e-12);
        doc.undo();
        assert!((doc.part(r).unwrap().xyz[2] - 0.225).abs() < 1e-12);
        assert!(doc.undo().is_none());
    }

    #[test]
    fn save_rewrites_only_what_changed() {
        let (_d, path) = window_copy();
        let before = std::fs::read_to_string(&path).unwrap();
        let mut doc = SceneDoc::open(&path).unwrap();
        let r = PartRef {
            obstacle: 0,
            part: 2,
        };
        let mut p = doc.part(r).unwrap().clone();
        p.size = Some([0.05, 0.08, 0.4]);
        doc.set_part(r, "resize left", p).unwrap();
        doc.add_part(None, "cylinder", [0.8, 0.0, 0.2]).unwrap();
        doc.save().unwrap();
        assert!(!doc.dirty());
        let after = std::fs::read_to_string(&path).unwrap();
        // the user's comments stay, the header first, the query's comments too
        assert!(after.starts_with("# A square window of four bars"));
        assert!(after.contains("# held 0.05 m off the end"));
        assert!(after.contains("# rod pushed through the window along +x"));
        assert!(after.contains("size = [0.05, 0.08, 0.4]"));
        // order of tables: robot, object, obstacles, query
        let at = |s: &str| after.find(s).unwrap_or_else(|| panic!("{s} in {after}"));
        assert!(at("[robot]") < at("[object]"));
        assert!(at("[object]") < at("[[obstacles]]"));
        assert!(at("name = \"obstacle1\"") < at("[query]"));
        // nothing left behind
        let leftovers: Vec<_> = std::fs::read_dir(path.parent().unwrap())
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().contains(".tmp-"))
            .collect();
        assert!(leftovers.is_empty());
        // reloads to the same scene
        let again = Scene::load(&path).unwrap();
        assert_eq!(again.file.obstacles, doc.obstacles());
        assert_eq!(again.parts.len(), 5);
        // everything before the obstacles is the user's text, byte for byte; the changed
        // obstacle is written fresh, the query as it was
        let head = |t: &str| t[..t.find("[[obstacles]]").unwrap()].to_string();
        assert_eq!(head(&after), head(&before));
        let query = |t: &str| t[t.find("[query]").unwrap()..].to_string();
        assert_eq!(query(&after), query(&before));
        assert!(after.contains("name = \"top\""));
        assert_ne!(before, after);
        // an unchanged document saves to the same text
        let mut doc2 = SceneDoc::open(&path).unwrap();
        doc2.save().unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), after);
    }

    #[test]
    fn snap_moves_a_part_until_it_touches() {
        let (_d, path) = window_copy();
        let mut doc = SceneDoc::open(&path).unwrap();
        // a 0.1 m cube 0.2 m above the top bar (top face of the bar at z = 0.7)
        let r = doc.add_part(Some(0), "box", [0.55, 0.0, 0.95]).unwrap();
        let moved = doc.snap(r, 1e-3).unwrap();
        assert!((moved - 0.201).abs() < 1e-4, "{moved}");
        let z = doc.part(r).unwrap().xyz[2];
        assert!((z - 0.749).abs() < 1e-4, "{z}");
        // touching now: a second snap does nothing
        assert_eq!(doc.snap(r, 1e-3).unwrap(), 0.0);
        assert_eq!(doc.undo_label(), Some("snap frame/box1"));
    }

    #[test]
    fn group_moves_parts_into_a_new_obstacle() {
        let (_d, path) = window_copy();
        let mut doc = SceneDoc::open(&path).unwrap();
        let refs = [
            PartRef {
                obstacle: 0,
                part: 0,
            },
            PartRef {
                obstacle: 0,
                part: 1,
            },
        ];
        let oi = doc.group(&refs, "rails").unwrap();
        assert_eq!(oi, 1);
        assert_eq!(doc.obstacles()[0].parts.len(), 2);
        let names: Vec<&str> = doc.scene().parts.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(
            names,
            ["frame/left", "frame/right", "rails/top", "rails/bottom"]
        );
        // grouping every part of an obstacle removes the emptied obstacle
        let all: Vec<PartRef> = (0..2).map(|part| PartRef { obstacle: 0, part }).collect();
        doc.group(&all, "posts").unwrap();
        let obs: Vec<&str> = doc.obstacles().iter().map(|o| o.name.as_str()).collect();
        assert_eq!(obs, ["rails", "posts"]);
        assert!(doc.group(&[], "none").is_err());
    }

    #[test]
    fn renames_follow_the_loader_rules() {
        let (_d, path) = window_copy();
        let mut doc = SceneDoc::open(&path).unwrap();
        let top = PartRef {
            obstacle: 0,
            part: 0,
        };
        doc.rename_part(top, "lintel").unwrap();
        doc.rename_obstacle(0, "gate").unwrap();
        assert_eq!(doc.scene().parts[0].name, "gate/lintel");
        let e = doc.rename_part(top, "bottom").unwrap_err().to_string();
        assert!(e.contains("share this name"), "{e}");
        let e = doc.rename_obstacle(0, "a/b").unwrap_err().to_string();
        assert!(e.contains("obstacles[0].name"), "{e}");
        assert_eq!(doc.undo().as_deref(), Some("rename frame"));
        assert_eq!(doc.scene().parts[0].name, "frame/lintel");
    }

    #[test]
    fn pick_hits_the_nearest_part() {
        let (_d, path) = window_copy();
        let doc = SceneDoc::open(&path).unwrap();
        // along -x at the top bar's height: its front face is at x = 0.575
        let (i, t) = pick(doc.scene(), [2.0, 0.0, 0.675], [-1.0, 0.0, 0.0]).unwrap();
        assert_eq!(doc.scene().parts[i].name, "frame/top");
        assert!((t - 1.425).abs() < 1e-4, "{t}");
        assert_eq!(
            doc.part_ref(i),
            Some(PartRef {
                obstacle: 0,
                part: 0
            })
        );
        // through the opening: nothing
        assert!(pick(doc.scene(), [2.0, 0.0, 0.45], [-1.0, 0.0, 0.0]).is_none());
    }
}
