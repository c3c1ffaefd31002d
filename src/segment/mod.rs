//! Automatic segmentation: from a scanned triangle mesh to proposed boxes, cylinders and
//! spheres, the sub-obstacles TAPOM's contact graph and loops are built from.
//!
//! The paper leaves this step to the user ("manual segmentation"); here it is proposed and
//! the user only corrects it. The stages, each reported through the event stream:
//!
//! 1. `mesh`: weld the vertices, split the surface into connected components and sample it
//!    (one sample per triangle, large triangles subdivided).
//! 2. `components`: components that come within the join distance of each other are one
//!    obstacle (a frame scanned as separate bars); far apart ones are separate obstacles.
//! 3. `decomposition`: an obstacle that one primitive fits is that primitive; else its
//!    solid is voxelised and covered by the largest boxes of voxels ([`boxes`]), or cut into
//!    VHACD's convex pieces on request ([`Method::Vhacd`]).
//! 4. `fitting`: each piece gets the best of a box, a cylinder and a sphere.
//! 5. `merging`: neighbouring pieces whose union one primitive fits within the tolerance are
//!    merged, best first, so a straight bar is one box and not ten.
//! 6. `refinement`: every sample goes to the part whose surface is nearest and the parts are
//!    fitted again (a piece's cut is a voxel off the member's face, or more for VHACD's).
//! 7. `contacts`: neighbouring parts are made to touch where the scan touches (a fitted face
//!    sits at the mean of noisy samples, so neighbours can end up a millimetre apart), so the
//!    contact graph and the loops see the scan's structure.

pub mod boxes;
pub mod fit;
pub mod scene;
pub mod synth;

use crate::draw::MeshData;
use crate::events::{Event, Observer};
use crate::scene::file::PartSpec;
use fit::{Fit, Samples, Shape};
use nalgebra::{Rotation3, UnitQuaternion, Vector3};
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::time::Instant;

/// How an obstacle that no single primitive fits is cut into pieces before fitting.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Method {
    /// The solid's voxels covered by the largest boxes ([`boxes`]): pieces follow the
    /// members of boards, bars, tubes and panels, and a junction is never cut across.
    #[default]
    Boxes,
    /// parry's VHACD convex pieces: for shapes that are not built of members (rocks,
    /// castings), at the price of pieces that straddle junctions.
    Vhacd,
}

impl Method {
    pub const ALL: [Method; 2] = [Method::Boxes, Method::Vhacd];

    pub fn name(self) -> &'static str {
        match self {
            Method::Boxes => "boxes",
            Method::Vhacd => "vhacd",
        }
    }
}

impl std::str::FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Method::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| format!("unknown method '{s}' (boxes or vhacd)"))
    }
}

/// What the segmenter may do.
#[derive(Clone, Debug)]
pub struct SegmentParams {
    /// RMS surface distance (m) a fitted part may have; merges are accepted within it.
    pub tolerance: f64,
    /// How pieces are cut.
    pub method: Method,
    /// Most pieces one obstacle is cut into (before merging).
    pub max_pieces: u32,
    /// Voxels along the obstacle's longest side, for either method.
    pub resolution: u32,
    /// VHACD concavity (share of the obstacle's size); only for [`Method::Vhacd`].
    pub concavity: f64,
    /// Components closer than this (m) are one obstacle; `None`: three tolerances.
    pub join: Option<f64>,
}

impl Default for SegmentParams {
    fn default() -> Self {
        SegmentParams {
            tolerance: 0.005,
            method: Method::Boxes,
            max_pieces: 64,
            resolution: 64,
            concavity: 0.002,
            join: None,
        }
    }
}

impl SegmentParams {
    /// Checks the values, naming the bad one.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return Err(format!(
                "tolerance must be a positive length, got {}",
                self.tolerance
            ));
        }
        if self.max_pieces == 0 {
            return Err("max_pieces must be at least 1".into());
        }
        if !(8..=512).contains(&self.resolution) {
            return Err(format!(
                "resolution must be in 8..=512, got {}",
                self.resolution
            ));
        }
        if !(self.concavity.is_finite() && (0.0..=1.0).contains(&self.concavity)) {
            return Err(format!(
                "concavity must be in [0, 1], got {}",
                self.concavity
            ));
        }
        if let Some(j) = self.join {
            if !(j.is_finite() && j >= 0.0) {
                return Err(format!("join must be a length >= 0, got {j}"));
            }
        }
        Ok(())
    }

    fn join(&self) -> f64 {
        self.join.unwrap_or(3.0 * self.tolerance)
    }
}

/// One proposed part: the primitive as the scene file writes it, with its fit.
#[derive(Clone, Debug)]
pub struct ProposedPart {
    pub spec: PartSpec,
    pub fit: Fit,
    /// Surface area (m^2) of the scan this part explains.
    pub area: f64,
}

/// One obstacle found in the mesh.
#[derive(Clone, Debug)]
pub struct ProposedObstacle {
    pub parts: Vec<ProposedPart>,
    /// Triangles of the mesh it was made from.
    pub triangles: usize,
    /// Pieces the decomposition cut it into, before merging.
    pub pieces: usize,
}

/// The segmenter's answer for one mesh.
#[derive(Clone, Debug)]
pub struct Segmentation {
    pub obstacles: Vec<ProposedObstacle>,
    pub triangles: usize,
    pub seconds: f64,
}

impl Segmentation {
    /// Every part, obstacle by obstacle.
    pub fn parts(&self) -> impl Iterator<Item = &ProposedPart> {
        self.obstacles.iter().flat_map(|o| o.parts.iter())
    }
}

/// Segments a mesh (world coordinates). `name` prefixes the part names in the events.
pub fn segment(
    mesh: &MeshData,
    params: &SegmentParams,
    name: &str,
    obs: &mut dyn Observer,
) -> Result<Segmentation, String> {
    params.validate()?;
    let t0 = Instant::now();
    let stage = |obs: &mut dyn Observer, s: &str| {
        obs.event(&Event::StageStarted {
            stage: s.to_string(),
        })
    };
    let done = |obs: &mut dyn Observer, s: &str, t: Instant| {
        obs.event(&Event::StageFinished {
            stage: s.to_string(),
            seconds: t.elapsed().as_secs_f64(),
        })
    };

    let t = Instant::now();
    stage(obs, "mesh");
    let surface = Surface::new(mesh, params)?;
    obs.event(&Event::Message {
        text: format!(
            "{name}: {} triangles, {} components, {} samples",
            surface.tris.len(),
            surface.components,
            surface.samples.len()
        ),
    });
    done(obs, "mesh", t);

    let t = Instant::now();
    stage(obs, "components");
    let groups = surface.groups(params.join());
    obs.event(&Event::Message {
        text: format!("{name}: {} obstacle(s)", groups.len()),
    });
    done(obs, "components", t);

    let mut obstacles = Vec::new();
    for (g, tris) in groups.iter().enumerate() {
        let label = if groups.len() > 1 {
            format!("{name}#{}", g + 1)
        } else {
            name.to_string()
        };
        obstacles.push(segment_group(&surface, tris, params, &label, obs));
    }
    // the largest obstacle first (it keeps the mesh's name)
    obstacles.sort_by_key(|o: &ProposedObstacle| std::cmp::Reverse(o.triangles));
    Ok(Segmentation {
        obstacles,
        triangles: surface.tris.len(),
        seconds: t0.elapsed().as_secs_f64(),
    })
}

/// Each triangle's unit normal, averaged twice with those of the triangles sharing a vertex
/// with it that face within 60 degrees of it (area-weighted). A scan's noise of a few
/// millimetres on triangles of a few millimetres turns single normals by tens of degrees,
/// enough to take a sample for the inside of the face it lies on; the threshold keeps the
/// sharp edges of boards and bars sharp.
fn smoothed_normals(verts: &[Vector3<f64>], tris: &[[u32; 3]]) -> Vec<Vector3<f64>> {
    let raw: Vec<Vector3<f64>> = tris
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| verts[i as usize]);
            (b - a).cross(&(c - a))
        })
        .collect();
    let unit = |v: &Vector3<f64>| v.try_normalize(1e-300).unwrap_or_else(Vector3::z);
    // triangles around each vertex (compressed rows)
    let mut start = vec![0u32; verts.len() + 1];
    for t in tris {
        for &v in t {
            start[v as usize + 1] += 1;
        }
    }
    for i in 0..verts.len() {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut around = vec![0u32; start[verts.len()] as usize];
    for (ti, t) in tris.iter().enumerate() {
        for &v in t {
            around[fill[v as usize] as usize] = ti as u32;
            fill[v as usize] += 1;
        }
    }
    let mut n: Vec<Vector3<f64>> = raw.iter().map(unit).collect();
    let ring = |v: u32| &around[start[v as usize] as usize..start[v as usize + 1] as usize];
    // noise across a face folds some triangles over: one whose edge neighbours agree with
    // each other but not with it takes their normal
    for _ in 0..2 {
        let fixed: Vec<Vector3<f64>> = tris
            .iter()
            .enumerate()
            .map(|(ti, t)| {
                // edge neighbours (a non-manifold edge may have more than one; six is plenty)
                let (mut buf, mut len) = ([0u32; 6], 0);
                for e in 0..3 {
                    let (a, b) = (t[e], t[(e + 1) % 3]);
                    for &g in ring(a) {
                        if g as usize != ti && len < buf.len() && ring(b).contains(&g) {
                            buf[len] = g;
                            len += 1;
                        }
                    }
                }
                let side = &buf[..len];
                let agree = side.len() >= 2
                    && side.iter().enumerate().all(|(k, &g)| {
                        side[k + 1..]
                            .iter()
                            .all(|&h| n[g as usize].dot(&n[h as usize]) > 0.5)
                    });
                let mean = unit(&side.iter().map(|&g| n[g as usize]).sum());
                if agree && mean.dot(&n[ti]) < 0.5 {
                    mean
                } else {
                    n[ti]
                }
            })
            .collect();
        n = fixed;
    }
    for _ in 0..2 {
        n = tris
            .iter()
            .enumerate()
            .map(|(ti, t)| {
                let own = n[ti];
                let mut sum = Vector3::zeros();
                for &v in t {
                    for &g in ring(v) {
                        // a neighbour of two or three shared vertices counts once per vertex:
                        // the edge neighbours weigh more, as they should
                        if n[g as usize].dot(&own) > 0.5 {
                            sum += n[g as usize] * raw[g as usize].norm();
                        }
                    }
                }
                unit(&sum)
            })
            .collect();
    }
    n
}

/// The welded, sampled mesh.
struct Surface {
    verts: Vec<Vector3<f64>>,
    tris: Vec<[u32; 3]>,
    /// Component of each triangle.
    comp: Vec<u32>,
    components: usize,
    samples: Samples,
    /// Triangle of each sample.
    sample_tri: Vec<u32>,
}

impl Surface {
    fn new(mesh: &MeshData, params: &SegmentParams) -> Result<Surface, String> {
        if !mesh.indices.len().is_multiple_of(3) {
            return Err(format!(
                "the mesh's index count {} is not a multiple of 3",
                mesh.indices.len()
            ));
        }
        if let Some((i, p)) = mesh
            .positions
            .iter()
            .enumerate()
            .find(|(_, p)| p.iter().any(|x| !x.is_finite()))
        {
            return Err(format!("vertex {i} is not finite: {p:?}"));
        }
        // weld vertices that coincide to 1 um (STL repeats every vertex per triangle)
        let mut ids: HashMap<[i64; 3], u32> = HashMap::new();
        let mut verts = Vec::new();
        let mut remap = Vec::with_capacity(mesh.positions.len());
        for p in &mesh.positions {
            let key = p.map(|x| (x as f64 * 1e6).round() as i64);
            let id = *ids.entry(key).or_insert_with(|| {
                verts.push(Vector3::new(p[0] as f64, p[1] as f64, p[2] as f64));
                (verts.len() - 1) as u32
            });
            remap.push(id);
        }
        let mut tris = Vec::with_capacity(mesh.indices.len() / 3);
        for t in mesh.indices.chunks_exact(3) {
            let t: [u32; 3] = std::array::from_fn(|k| t[k]);
            if let Some(&bad) = t.iter().find(|&&i| i as usize >= remap.len()) {
                return Err(format!(
                    "a triangle uses vertex {bad}, but the mesh has {}",
                    remap.len()
                ));
            }
            let t = t.map(|i| remap[i as usize]);
            if t[0] != t[1] && t[1] != t[2] && t[0] != t[2] {
                tris.push(t);
            }
        }
        if tris.is_empty() {
            return Err("the mesh has no triangles".into());
        }
        // connected components over shared vertices
        let mut uf = UnionFind::new(verts.len());
        for t in &tris {
            uf.union(t[0] as usize, t[1] as usize);
            uf.union(t[0] as usize, t[2] as usize);
        }
        let mut comp_ids: HashMap<usize, u32> = HashMap::new();
        let comp: Vec<u32> = tris
            .iter()
            .map(|t| {
                let root = uf.find(t[0] as usize);
                let next = comp_ids.len() as u32;
                *comp_ids.entry(root).or_insert(next)
            })
            .collect();
        let normals = smoothed_normals(&verts, &tris);
        // samples: a triangle's centroid, or a grid of sub-triangle centroids for a big one
        let (mut lo, mut hi) = (Vector3::repeat(f64::MAX), Vector3::repeat(f64::MIN));
        for v in &verts {
            lo = lo.inf(v);
            hi = hi.sup(v);
        }
        let spacing = (params.tolerance * 2.0).max((hi - lo).norm() / 150.0);
        let mut samples = Samples::default();
        let mut sample_tri = Vec::new();
        for (ti, t) in tris.iter().enumerate() {
            let [a, b, c] = t.map(|i| verts[i as usize]);
            let cross = (b - a).cross(&(c - a));
            let area = cross.norm() * 0.5;
            if area.is_nan() || area <= 0.0 {
                continue;
            }
            let n = normals[ti];
            let longest = (b - a).norm().max((c - b).norm()).max((a - c).norm());
            let k = ((longest / spacing).ceil() as usize).clamp(1, 32);
            let w = area / (k * k) as f64;
            let (u, v) = ((b - a) / k as f64, (c - a) / k as f64);
            for i in 0..k {
                for j in 0..k - i {
                    let base = a + u * i as f64 + v * j as f64;
                    samples.p.push(base + (u + v) / 3.0);
                    samples.n.push(n);
                    samples.w.push(w);
                    sample_tri.push(ti as u32);
                    if i + j + 1 < k {
                        samples.p.push(base + (u + v) * (2.0 / 3.0));
                        samples.n.push(n);
                        samples.w.push(w);
                        sample_tri.push(ti as u32);
                    }
                }
            }
        }
        if samples.is_empty() {
            return Err("every triangle of the mesh has zero area".into());
        }
        Ok(Surface {
            verts,
            tris,
            comp,
            components: comp_ids.len(),
            samples,
            sample_tri,
        })
    }

    /// Triangles by obstacle: components whose samples come within about `join` of each other.
    fn groups(&self, join: f64) -> Vec<Vec<u32>> {
        let cell = join.max(1e-6);
        let mut cells: HashMap<[i64; 3], BTreeSet<u32>> = HashMap::new();
        for (i, p) in self.samples.p.iter().enumerate() {
            let key = [p.x, p.y, p.z].map(|x| (x / cell).floor() as i64);
            cells
                .entry(key)
                .or_default()
                .insert(self.comp[self.sample_tri[i] as usize]);
        }
        let mut uf = UnionFind::new(self.components);
        for (key, comps) in &cells {
            let first = *comps.iter().next().unwrap_or(&0);
            for &c in comps {
                uf.union(first as usize, c as usize);
            }
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        if let Some(other) = cells.get(&[key[0] + dx, key[1] + dy, key[2] + dz]) {
                            for &c in other {
                                uf.union(first as usize, c as usize);
                            }
                        }
                    }
                }
            }
        }
        let mut by_root: BTreeMap<usize, Vec<u32>> = BTreeMap::new();
        for (t, &c) in self.comp.iter().enumerate() {
            by_root
                .entry(uf.find(c as usize))
                .or_default()
                .push(t as u32);
        }
        by_root.into_values().collect()
    }
}

struct UnionFind(Vec<usize>);

impl UnionFind {
    fn new(n: usize) -> Self {
        UnionFind((0..n).collect())
    }
    fn find(&mut self, mut x: usize) -> usize {
        while self.0[x] != x {
            self.0[x] = self.0[self.0[x]];
            x = self.0[x];
        }
        x
    }
    fn union(&mut self, a: usize, b: usize) {
        let (a, b) = (self.find(a), self.find(b));
        if a != b {
            self.0[a.max(b)] = a.min(b);
        }
    }
}

/// A piece of one obstacle: its samples and its fit.
struct Piece {
    samples: Vec<u32>,
    fit: Option<Fit>,
    area: f64,
}

fn segment_group(
    surface: &Surface,
    tris: &[u32],
    params: &SegmentParams,
    label: &str,
    obs: &mut dyn Observer,
) -> ProposedObstacle {
    let tol = params.tolerance;
    let s = &surface.samples;
    let in_group: BTreeSet<u32> = tris.iter().copied().collect();
    let group_samples: Vec<u32> = (0..s.len() as u32)
        .filter(|&i| in_group.contains(&surface.sample_tri[i as usize]))
        .collect();

    let area_of = |idx: &[u32]| idx.iter().map(|&i| s.w[i as usize]).sum::<f64>();
    let stage = |obs: &mut dyn Observer, name: &str| {
        obs.event(&Event::StageStarted {
            stage: name.to_string(),
        });
        Instant::now()
    };
    let finish = |obs: &mut dyn Observer, name: &str, t: Instant| {
        obs.event(&Event::StageFinished {
            stage: name.to_string(),
            seconds: t.elapsed().as_secs_f64(),
        })
    };

    // --- decomposition: one primitive for the whole obstacle when one fits (a pipe, a
    // ball, a lone bar), else the method's pieces
    let t = stage(obs, "decomposition");
    let whole = fit::best(s, &group_samples, tol).map(|(f, _)| f);
    let (pieces_samples, adjacency) = match whole.as_ref().filter(|f| accepts(f, tol)) {
        Some(_) => {
            obs.event(&Event::Message {
                text: format!("{label}: one primitive fits the whole obstacle"),
            });
            (vec![group_samples.clone()], BTreeSet::new())
        }
        None => {
            if params.method == Method::Vhacd {
                let (p, a, stray) = decompose(surface, tris, &group_samples, params);
                obs.event(&Event::Message {
                    text: format!(
                        "{label}: VHACD cut {} convex piece(s); {stray} stray sample(s) left out",
                        p.len()
                    ),
                });
                (p, a)
            } else {
                let d = boxes::decompose(
                    s,
                    &group_samples,
                    params.resolution,
                    params.max_pieces as usize,
                );
                obs.event(&Event::Message {
                    text: format!(
                        "{label}: {} box(es) of {:.1} mm voxels along the {} axes; {} solid voxel(s) left to the nearest box",
                        d.pieces.len(),
                        d.voxel * 1e3,
                        if d.world_frame { "world" } else { "surface's own" },
                        d.leftover
                    ),
                });
                (d.pieces, d.adjacency)
            }
        }
    };
    let n_pieces = pieces_samples.len();
    finish(obs, "decomposition", t);

    // --- fitting
    let t = stage(obs, "fitting");
    let mut pieces: Vec<Option<Piece>> = pieces_samples
        .into_iter()
        .map(|idx| {
            let fit = fit::best(s, &idx, tol).map(|(f, _)| f);
            Some(Piece {
                area: area_of(&idx),
                samples: idx,
                fit,
            })
        })
        .collect();
    finish(obs, "fitting", t);

    // --- merging and refinement, twice: refinement can make pieces that were blocked by a
    // neighbour's sliver mergeable
    let mut adj: BTreeSet<(usize, usize)> = adjacency;
    let mut merges = 0;
    let mut rounds = 0;
    let (mut t_merge, mut t_refine) = (0.0, 0.0);
    obs.event(&Event::StageStarted {
        stage: "merging".into(),
    });
    for pass in 0..2 {
        let t = Instant::now();
        merges += merge_pass(s, &mut pieces, &mut adj, tol);
        if pass == 0 {
            absorb_small(s, &mut pieces, &mut adj, tol);
        }
        t_merge += t.elapsed().as_secs_f64();
        let t = Instant::now();
        let (r, changed) = refine(s, &mut pieces, &group_samples, params);
        rounds += r;
        t_refine += t.elapsed().as_secs_f64();
        if !changed {
            break;
        }
    }
    obs.event(&Event::Message {
        text: format!(
            "{label}: {merges} merge(s); samples reassigned to the nearest part in {rounds} round(s)"
        ),
    });
    obs.event(&Event::StageFinished {
        stage: "merging".into(),
        seconds: t_merge,
    });
    obs.event(&Event::StageStarted {
        stage: "refinement".into(),
    });
    obs.event(&Event::StageFinished {
        stage: "refinement".into(),
        seconds: t_refine,
    });
    let kept: Vec<usize> = (0..pieces.len())
        .filter(|&i| pieces[i].as_ref().is_some_and(|p| p.fit.is_some()))
        .collect();

    // --- contacts: neighbours touch
    let t = Instant::now();
    obs.event(&Event::StageStarted {
        stage: "contacts".into(),
    });
    let mut shapes = part_shapes(&pieces, &kept);
    // neighbours: the pieces found touching, and any two parts whose surfaces come
    // within the join distance (holes in a scan can cut the voxel adjacency)
    let slot: HashMap<usize, usize> = kept.iter().enumerate().map(|(k, &i)| (i, k)).collect();
    let mut pairs: BTreeSet<(usize, usize)> = adj
        .iter()
        .filter_map(|&(a, b)| Some((*slot.get(&a)?, *slot.get(&b)?)))
        .map(|(a, b)| (a.min(b), a.max(b)))
        .collect();
    for a in 0..shapes.len() {
        for b in a + 1..shapes.len() {
            let (pa, sa) = to_parry(&shapes[a]);
            let (pb, sb) = to_parry(&shapes[b]);
            if parry3d::query::distance(&pa, sa.as_ref(), &pb, sb.as_ref())
                .is_ok_and(|d| (d.distance as f64) <= params.join())
            {
                pairs.insert((a, b));
            }
        }
    }
    let mut closed = 0;
    for &(a, b) in &pairs {
        if close_gap(&mut shapes, a, b, params.join() + tol) {
            closed += 1;
        }
    }
    obs.event(&Event::Message {
        text: format!(
            "{label}: {} neighbouring pair(s), {closed} gap(s) closed",
            pairs.len()
        ),
    });
    obs.event(&Event::StageFinished {
        stage: "contacts".into(),
        seconds: t.elapsed().as_secs_f64(),
    });

    // --- the parts, named by shape
    let mut parts = Vec::new();
    let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
    for (k, &i) in kept.iter().enumerate() {
        let p = pieces[i].as_ref().expect("kept");
        let fit = fit::score(shapes[k].clone(), s, &p.samples);
        let n = counts.entry(fit.shape.kind()).or_insert(0);
        *n += 1;
        let spec = to_spec(&fit.shape, format!("{}{}", fit.shape.kind(), n));
        obs.event(&Event::SegmentPart {
            obstacle: label.to_string(),
            part: spec.name.clone().unwrap_or_default(),
            shape: fit.shape.kind().to_string(),
            rms: fit.rms,
            max: fit.max,
        });
        parts.push(ProposedPart {
            spec,
            fit,
            area: p.area,
        });
    }
    ProposedObstacle {
        parts,
        triangles: tris.len(),
        pieces: n_pieces,
    }
}

/// A fit good enough to stand as one part: its trimmed RMS within the tolerance, and 90 %
/// of the samples within two tolerances (the trimmed RMS alone would let a tenth of the
/// samples be anywhere).
fn accepts(f: &Fit, tol: f64) -> bool {
    f.trimmed <= tol && f.q90 <= 2.0 * tol
}

/// Merges the adjacent pair whose union fits best, while one fits within tolerance.
/// Returns the number of merges.
fn merge_pass(
    s: &Samples,
    pieces: &mut [Option<Piece>],
    adj: &mut BTreeSet<(usize, usize)>,
    tol: f64,
) -> usize {
    let mut cache: HashMap<(usize, usize), Option<Fit>> = HashMap::new();
    let mut merges = 0;
    loop {
        let mut best: Option<((usize, usize), Fit)> = None;
        for &(a, b) in adj.iter() {
            let fit = cache
                .entry((a, b))
                .or_insert_with(|| {
                    let (pa, pb) = (pieces[a].as_ref()?, pieces[b].as_ref()?);
                    let mut idx = pa.samples.clone();
                    idx.extend_from_slice(&pb.samples);
                    fit::best(s, &idx, tol).map(|(f, _)| f)
                })
                .clone();
            if let Some(f) = fit.filter(|f| accepts(f, tol)) {
                if best.as_ref().is_none_or(|(_, b)| f.trimmed < b.trimmed) {
                    best = Some(((a, b), f));
                }
            }
        }
        let Some(((a, b), fit)) = best else {
            return merges;
        };
        let pb = pieces[b].take().expect("merged piece");
        let pa = pieces[a].as_mut().expect("kept piece");
        pa.samples.extend(pb.samples);
        pa.area += pb.area;
        pa.fit = Some(fit);
        merges += 1;
        rewire(adj, b, a);
        let stale: Vec<(usize, usize)> = cache
            .keys()
            .copied()
            .filter(|&(x, y)| x == a || y == a || x == b || y == b)
            .collect();
        for k in stale {
            cache.remove(&k);
        }
    }
}

/// Every edge of `from` becomes an edge of `to` (self-loops dropped).
fn rewire(adj: &mut BTreeSet<(usize, usize)>, from: usize, to: usize) {
    let touched: Vec<(usize, usize)> = adj
        .iter()
        .copied()
        .filter(|&(x, y)| x == from || y == from)
        .collect();
    for e in touched {
        adj.remove(&e);
        let other = if e.0 == from { e.1 } else { e.0 };
        if other != to {
            adj.insert((to.min(other), to.max(other)));
        }
    }
}

/// A piece too small to stand alone (a sliver a cut left over) joins the neighbour whose part
/// already explains its samples; a few stray triangles that explain nothing are dropped.
fn absorb_small(
    s: &Samples,
    pieces: &mut [Option<Piece>],
    adj: &mut BTreeSet<(usize, usize)>,
    tol: f64,
) {
    let total: f64 = pieces.iter().flatten().map(|p| p.area).sum();
    let small: Vec<usize> = (0..pieces.len())
        .filter(|&i| {
            pieces[i]
                .as_ref()
                .is_some_and(|p| p.area < 0.01 * total || p.fit.is_none())
        })
        .collect();
    for i in small {
        let Some(p) = pieces[i].as_ref() else {
            continue;
        };
        let mut host: Option<(usize, f64)> = None;
        for &(a, b) in adj.iter() {
            let j = match (a == i, b == i) {
                (true, _) => b,
                (_, true) => a,
                _ => continue,
            };
            let Some(f) = pieces[j].as_ref().and_then(|q| q.fit.as_ref()) else {
                continue;
            };
            let e = fit::score(f.shape.clone(), s, &p.samples).trimmed;
            if e <= 2.0 * tol && host.is_none_or(|(_, r)| e < r) {
                host = Some((j, e));
            }
        }
        if let Some((j, _)) = host {
            let p = pieces[i].take().expect("small piece");
            let q = pieces[j].as_mut().expect("host piece");
            q.samples.extend(p.samples);
            q.area += p.area;
            rewire(adj, i, j);
        } else if p.area < 0.002 * total || p.fit.is_none() {
            pieces[i] = None;
            let touched: Vec<(usize, usize)> = adj
                .iter()
                .copied()
                .filter(|&(x, y)| x == i || y == i)
                .collect();
            for e in touched {
                adj.remove(&e);
            }
        }
    }
}

/// The fitted shapes of the pieces `kept` (each has a fit).
fn part_shapes(pieces: &[Option<Piece>], kept: &[usize]) -> Vec<Shape> {
    kept.iter()
        .map(|&i| {
            pieces[i]
                .as_ref()
                .and_then(|p| p.fit.as_ref())
                .expect("fit")
                .shape
                .clone()
        })
        .collect()
}

/// A cut does not follow the members' boundaries exactly, so a piece can hold a corner of its
/// neighbour: every sample goes to the part whose surface is nearest and the parts are
/// fitted again, until no sample changes part (at most eight rounds). Returns the rounds
/// and whether anything changed.
fn refine(
    s: &Samples,
    pieces: &mut [Option<Piece>],
    group_samples: &[u32],
    params: &SegmentParams,
) -> (usize, bool) {
    let tol = params.tolerance;
    let kept: Vec<usize> = (0..pieces.len())
        .filter(|&i| pieces[i].as_ref().is_some_and(|p| p.fit.is_some()))
        .collect();
    let mut any = false;
    // the rounds work on an even spread of the samples (fits use at most FIT_SAMPLES per
    // part anyway); the last step hands every sample to its part
    let work = fit::spread(group_samples, 40 * fit::FIT_SAMPLES);
    let nearest_part = |shapes: &[Shape], i: u32| -> Option<usize> {
        let (p, n) = (&s.p[i as usize], &s.n[i as usize]);
        // a sample on a board's face beside a T-junction is as near to the end face of the
        // board resting there as to its own: the face that looks its way owns it
        let (k, _) = (0..shapes.len())
            .map(|k| (k, fit::facing_distance(&shapes[k], p, n, tol)))
            .min_by(|a, b| a.1.total_cmp(&b.1))?;
        let d = shapes[k].surface_distance(p);
        // far from every part: a stray scan point, not evidence for any of them
        (d <= params.join() + 3.0 * tol).then_some(k)
    };
    let mut rounds = 8;
    let mut owner: Vec<Option<usize>> = vec![None; work.len()];
    for round in 0..8 {
        let shapes = part_shapes(pieces, &kept);
        let mut owned: Vec<Vec<u32>> = vec![Vec::new(); kept.len()];
        let mut moved = 0usize;
        for (w, &i) in work.iter().enumerate() {
            let k = nearest_part(&shapes, i);
            if k != owner[w] {
                moved += 1;
                owner[w] = k;
            }
            if let Some(k) = k {
                owned[k].push(i);
            }
        }
        // settled: the few samples still moving sit on the seams between parts, where a
        // refit moves no face
        if round > 0 && moved * 200 < work.len() {
            rounds = round + 1;
            break;
        }
        let mut changed = false;
        for (k, &i) in kept.iter().enumerate() {
            let piece = pieces[i].as_mut().expect("kept");
            if owned[k].len() < 8 || owned[k] == piece.samples {
                continue;
            }
            if let Some((f, _)) = fit::best(s, &owned[k], tol) {
                piece.samples = std::mem::take(&mut owned[k]);
                piece.fit = Some(f);
                changed = true;
            }
        }
        any |= changed;
        if !changed {
            rounds = round + 1;
            break;
        }
    }
    let shapes = part_shapes(pieces, &kept);
    let mut owned: Vec<Vec<u32>> = vec![Vec::new(); kept.len()];
    for &i in group_samples {
        if let Some(k) = nearest_part(&shapes, i) {
            owned[k].push(i);
        }
    }
    for (k, &i) in kept.iter().enumerate() {
        let piece = pieces[i].as_mut().expect("kept");
        piece.area = owned[k].iter().map(|&j| s.w[j as usize]).sum();
        piece.samples = std::mem::take(&mut owned[k]);
    }
    (rounds, any)
}

/// VHACD's convex pieces of the triangles `tris`, as sets of samples, and which pieces touch
/// (their voxels are face neighbours).
fn decompose(
    surface: &Surface,
    tris: &[u32],
    group_samples: &[u32],
    params: &SegmentParams,
) -> (Vec<Vec<u32>>, BTreeSet<(usize, usize)>, usize) {
    use parry3d::transformation::vhacd::{VHACDParameters, VHACD};
    use parry3d::transformation::voxelization::FillMode;
    let mut local: HashMap<u32, u32> = HashMap::new();
    let mut points: Vec<glam::Vec3> = Vec::new();
    let mut indices: Vec<[u32; 3]> = Vec::with_capacity(tris.len());
    for &t in tris {
        let tri = surface.tris[t as usize].map(|v| {
            *local.entry(v).or_insert_with(|| {
                let p = surface.verts[v as usize];
                points.push(glam::Vec3::new(p.x as f32, p.y as f32, p.z as f32));
                (points.len() - 1) as u32
            })
        });
        indices.push(tri);
    }
    let vh = VHACDParameters {
        concavity: params.concavity as f32,
        resolution: params.resolution,
        max_convex_hulls: params.max_pieces,
        fill_mode: FillMode::FloodFill {
            detect_cavities: false,
        },
        ..Default::default()
    };
    let result = VHACD::decompose(&vh, &points, &indices, false);
    let parts = result.voxel_parts();
    if parts.is_empty() {
        return (vec![group_samples.to_vec()], BTreeSet::new(), 0);
    }
    let origin = parts[0].origin;
    let scale = parts[0].scale;
    let mut owner: HashMap<[i32; 3], usize> = HashMap::new();
    for (k, part) in parts.iter().enumerate() {
        for v in part.voxels() {
            owner.insert([v.coords.x, v.coords.y, v.coords.z], k);
        }
    }
    let mut adjacency = BTreeSet::new();
    for (&c, &k) in &owner {
        for d in [[1, 0, 0], [0, 1, 0], [0, 0, 1]] {
            if let Some(&j) = owner.get(&[c[0] + d[0], c[1] + d[1], c[2] + d[2]]) {
                if j != k {
                    adjacency.insert((k.min(j), k.max(j)));
                }
            }
        }
    }
    // each sample goes to the piece owning the nearest voxel
    let mut out = vec![Vec::new(); parts.len()];
    let mut orphans = 0usize;
    for &i in group_samples {
        let p = surface.samples.p[i as usize];
        let g = [p.x, p.y, p.z]
            .iter()
            .zip([origin.x, origin.y, origin.z])
            .map(|(x, o)| (x - o as f64) / scale as f64)
            .collect::<Vec<_>>();
        let mut best: Option<(f64, usize)> = None;
        for reach in [1i32, 2, 3] {
            let base = [
                g[0].round() as i32,
                g[1].round() as i32,
                g[2].round() as i32,
            ];
            for dx in -reach..=reach {
                for dy in -reach..=reach {
                    for dz in -reach..=reach {
                        let c = [base[0] + dx, base[1] + dy, base[2] + dz];
                        if let Some(&k) = owner.get(&c) {
                            let d2 = (0..3).map(|a| (c[a] as f64 - g[a]).powi(2)).sum::<f64>();
                            if best.is_none_or(|(b, _)| d2 < b) {
                                best = Some((d2, k));
                            }
                        }
                    }
                }
            }
            if best.is_some() {
                break;
            }
        }
        match best {
            Some((_, k)) => out[k].push(i),
            None => orphans += 1,
        }
    }
    // samples more than three voxels from every piece (stray scan points VHACD's fill did
    // not reach) are left out rather than bending some piece's fit; the caller reports them
    // pieces with no samples (inside the solid) are dropped
    let (out, adjacency) = drop_empty(out, adjacency);
    (out, adjacency, orphans)
}

/// The pieces that own samples, with the adjacency renumbered to match: either
/// decomposition can make pieces deep inside the solid that no surface sample is nearest to.
fn drop_empty(
    mut pieces: Vec<Vec<u32>>,
    adjacency: BTreeSet<(usize, usize)>,
) -> (Vec<Vec<u32>>, BTreeSet<(usize, usize)>) {
    let keep: Vec<usize> = (0..pieces.len())
        .filter(|&k| !pieces[k].is_empty())
        .collect();
    let new_id: HashMap<usize, usize> = keep.iter().enumerate().map(|(n, &k)| (k, n)).collect();
    let adjacency = adjacency
        .into_iter()
        .filter_map(|(a, b)| Some((*new_id.get(&a)?, *new_id.get(&b)?)))
        .collect();
    let pieces = keep
        .into_iter()
        .map(|k| std::mem::take(&mut pieces[k]))
        .collect();
    (pieces, adjacency)
}

fn to_parry(shape: &Shape) -> (parry3d::math::Pose, parry3d::shape::SharedShape) {
    let (prim, pose) = to_primitive(shape);
    prim.placed_shape(&pose)
        .expect("a box, cylinder or sphere has a shape")
}

/// The scene's primitive and its pose.
pub fn to_primitive(shape: &Shape) -> (crate::geometry::Primitive, crate::math::Pose) {
    use crate::geometry::Primitive;
    let iso = |c: &Vector3<f64>, r: &Rotation3<f64>| {
        nalgebra::Isometry3::from_parts(
            nalgebra::Translation3::from(*c),
            UnitQuaternion::from_rotation_matrix(r),
        )
    };
    match shape {
        Shape::Box {
            center,
            rotation,
            size,
        } => (Primitive::Box { size: *size }, iso(center, rotation)),
        Shape::Cylinder {
            center,
            rotation,
            radius,
            length,
        } => (
            Primitive::Cylinder {
                radius: *radius,
                length: *length,
            },
            iso(center, rotation),
        ),
        Shape::Sphere { center, radius } => (
            Primitive::Sphere { radius: *radius },
            iso(center, &Rotation3::identity()),
        ),
    }
}

/// Moves the face of `a` or `b` that looks at the other out to it when the two are less
/// than `reach` apart and not touching. Returns whether a gap was closed.
fn close_gap(shapes: &mut [Shape], a: usize, b: usize, reach: f64) -> bool {
    const OVERLAP: f64 = 2e-4;
    let (pa, sa) = to_parry(&shapes[a]);
    let (pb, sb) = to_parry(&shapes[b]);
    let Ok(cp) = parry3d::query::closest_points(&pa, sa.as_ref(), &pb, sb.as_ref(), reach as f32)
    else {
        return false;
    };
    let parry3d::query::ClosestPoints::WithinMargin(x, y) = cp else {
        return false;
    };
    let gap = Vector3::new((y - x).x as f64, (y - x).y as f64, (y - x).z as f64);
    let d = gap.norm();
    if d <= OVERLAP * 0.5 {
        return false;
    }
    let dir = gap / d;
    // each side's best way to reach the other: how well one of its own axes points there
    let grow = |shape: &Shape, dir: Vector3<f64>| -> (f64, Shape) {
        let amount = d + OVERLAP;
        match shape.clone() {
            Shape::Box {
                center,
                rotation,
                mut size,
            } => {
                let (k, c) = (0..3)
                    .map(|k| (k, (rotation * Vector3::ith(k, 1.0)).dot(&dir)))
                    .max_by(|x, y| x.1.abs().total_cmp(&y.1.abs()))
                    .expect("three axes");
                let axis = rotation * Vector3::ith(k, 1.0) * c.signum();
                // a bar grows longer, not fatter: of two boxes facing the gap equally, the
                // one whose long axis points there reaches out (its end is a cut, not a face)
                let long = size[k] / size.iter().cloned().fold(f64::MIN, f64::max);
                size[k] += amount / c.abs();
                (
                    c.abs() * (1.0 + long),
                    Shape::Box {
                        center: center + axis * (amount / c.abs() * 0.5),
                        rotation,
                        size,
                    },
                )
            }
            Shape::Cylinder {
                center,
                rotation,
                radius,
                length,
            } => {
                let axis = rotation * Vector3::z();
                let c = axis.dot(&dir);
                if c.abs() > 0.5 {
                    let axis = axis * c.signum();
                    let long = length / (2.0 * radius).max(length);
                    (
                        c.abs() * (1.0 + long),
                        Shape::Cylinder {
                            center: center + axis * (amount / c.abs() * 0.5),
                            rotation,
                            radius,
                            length: length + amount / c.abs(),
                        },
                    )
                } else {
                    (
                        0.3,
                        Shape::Cylinder {
                            center,
                            rotation,
                            radius: radius + amount,
                            length,
                        },
                    )
                }
            }
            Shape::Sphere { center, radius } => (
                0.3,
                Shape::Sphere {
                    center,
                    radius: radius + amount,
                },
            ),
        }
    };
    let (qa, ga) = grow(&shapes[a], dir);
    let (qb, gb) = grow(&shapes[b], -dir);
    if qa >= qb {
        shapes[a] = ga;
    } else {
        shapes[b] = gb;
    }
    true
}

/// Rounds to 0.1 mm (positions, sizes) and 1e-5 rad, so written scenes read cleanly.
fn round(x: f64, step: f64) -> f64 {
    let r = (x / step).round() * step;
    if r == 0.0 {
        0.0
    } else {
        (r * 1e9).round() / 1e9
    }
}

/// The scene file's part for a fitted shape. A box's axes are renamed so that its frame is
/// as close to the world's as its orientation allows (an axis-aligned box gets rpy 0).
pub fn to_spec(shape: &Shape, name: String) -> PartSpec {
    let xyz = |c: &Vector3<f64>| [c.x, c.y, c.z].map(|v| round(v, 1e-4));
    let rpy_of = |r: &Rotation3<f64>| {
        let (a, b, c) = r.euler_angles();
        [a, b, c].map(|v| round(v, 1e-5))
    };
    match shape {
        Shape::Box {
            center,
            rotation,
            size,
        } => {
            let (rotation, size) = canonical_box(rotation, size);
            PartSpec {
                name: Some(name),
                shape: "box".into(),
                size: Some(size.map(|v| round(v, 1e-4))),
                radius: None,
                length: None,
                xyz: xyz(center),
                rpy: rpy_of(&rotation),
            }
        }
        Shape::Cylinder {
            center,
            rotation,
            radius,
            length,
        } => {
            // the axis's sign is free: point it up (or +y, +x) so rpy reads small
            let mut axis = rotation * Vector3::z();
            let lead = (0..3).rev().find(|&k| axis[k].abs() > 1e-6).unwrap_or(2);
            if axis[lead] < 0.0 {
                axis = -axis;
            }
            let rot = Rotation3::rotation_between(&Vector3::z(), &axis).unwrap_or_else(|| {
                Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
            });
            PartSpec {
                name: Some(name),
                shape: "cylinder".into(),
                size: None,
                radius: Some(round(*radius, 1e-4)),
                length: Some(round(*length, 1e-4)),
                xyz: xyz(center),
                rpy: rpy_of(&rot),
            }
        }
        Shape::Sphere { center, radius } => PartSpec {
            name: Some(name),
            shape: "sphere".into(),
            size: None,
            radius: Some(round(*radius, 1e-4)),
            length: None,
            xyz: xyz(center),
            rpy: [0.0; 3],
        },
    }
}

/// The six orders of the three axes.
const AXIS_ORDERS: [[usize; 3]; 6] = [
    [0, 1, 2],
    [0, 2, 1],
    [1, 0, 2],
    [1, 2, 0],
    [2, 0, 1],
    [2, 1, 0],
];

/// A box's frame with its axes permuted and flipped so that each is as close as possible to
/// the world axis of the same name (the box is the same set of points).
fn canonical_box(r: &Rotation3<f64>, size: &[f64; 3]) -> (Rotation3<f64>, [f64; 3]) {
    let cols: [Vector3<f64>; 3] = std::array::from_fn(|k| r * Vector3::ith(k, 1.0));
    let mut best: Option<(f64, [usize; 3])> = None;
    for perm in AXIS_ORDERS {
        let score: f64 = (0..3).map(|w| cols[perm[w]][w].abs()).sum();
        if best.is_none_or(|(b, _)| score > b) {
            best = Some((score, perm));
        }
    }
    let perm = best.expect("six permutations").1;
    let mut axes: [Vector3<f64>; 3] = std::array::from_fn(|w| {
        let c = cols[perm[w]];
        if c[w] < 0.0 {
            -c
        } else {
            c
        }
    });
    // keep it right-handed: flip the axis least aligned with its world axis
    if axes[0].cross(&axes[1]).dot(&axes[2]) < 0.0 {
        let worst = (0..3)
            .min_by(|&a, &b| axes[a][a].abs().total_cmp(&axes[b][b].abs()))
            .expect("three axes");
        axes[worst] = -axes[worst];
    }
    let m = nalgebra::Matrix3::from_columns(&axes);
    (
        Rotation3::from_matrix(&m),
        [size[perm[0]], size[perm[1]], size[perm[2]]],
    )
}
