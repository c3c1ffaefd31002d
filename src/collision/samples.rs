//! Test and benchmark inputs for checkers, drawn reproducibly from a seed: uniform states,
//! states near contact (found by bisection between a free and a colliding state, then
//! jittered), and short edges from free states. The fast checker is held to the reference
//! on these; benchmarks time both on them.

use super::Checker;
use rand::{Rng, SeedableRng};

fn uniform(checker: &Checker, rng: &mut impl Rng) -> Vec<f64> {
    checker
        .robot
        .limits()
        .iter()
        .map(|&(lo, hi)| rng.random_range(lo.max(-3.2)..hi.min(3.2).max(lo.max(-3.2) + 1e-9)))
        .collect()
}

/// `n` uniform states within the joint limits (clipped to +-3.2 rad).
pub fn random_states(checker: &Checker, n: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    (0..n).map(|_| uniform(checker, &mut rng)).collect()
}

/// Up to `n` states near contact, as a planner meets them in a narrow passage: the
/// boundary between a free state and a colliding one up to 0.4 rad away (bisected to 1e-5
/// rad), moved by a random joint offset of 1e-5 to 3e-2 rad. About half are free. Decided
/// with the reference checker, so the inputs do not depend on the checker under test.
/// Empty when no free state turns up (a scene whose whole space collides).
pub fn near_contact_states(checker: &Checker, n: usize, seed: u64) -> Vec<Vec<f64>> {
    let reference = checker.reference();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let limits = checker.robot.limits();
    let clip = |q: &mut Vec<f64>| {
        for (v, &(lo, hi)) in q.iter_mut().zip(&limits) {
            *v = v.clamp(lo, hi);
        }
    };
    let mut out = Vec::with_capacity(n);
    let mut tries = 0;
    while out.len() < n && tries < 200 * n.max(10) {
        tries += 1;
        let free = uniform(checker, &mut rng);
        if !reference.is_valid(&free) {
            continue;
        }
        let mut hit = None;
        for _ in 0..20 {
            let mut q: Vec<f64> = free
                .iter()
                .map(|v| v + rng.random_range(-0.4..0.4))
                .collect();
            clip(&mut q);
            if !reference.is_valid(&q) {
                hit = Some(q);
                break;
            }
        }
        let Some(hit) = hit else { continue };
        let (mut lo, mut hi) = (0.0f64, 1.0f64);
        let at = |s: f64| -> Vec<f64> {
            free.iter()
                .zip(&hit)
                .map(|(a, b)| a + (b - a) * s)
                .collect()
        };
        while (hi - lo) * 0.4 > 1e-5 {
            let mid = 0.5 * (lo + hi);
            if reference.is_valid(&at(mid)) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let boundary = at(0.5 * (lo + hi));
        // a few jittered states around each boundary point
        for _ in 0..4 {
            if out.len() >= n {
                break;
            }
            let scale = 10f64.powf(rng.random_range(-5.0..-1.5));
            let mut q: Vec<f64> = boundary
                .iter()
                .map(|v| v + scale * rng.random_range(-1.0..1.0))
                .collect();
            clip(&mut q);
            out.push(q);
        }
    }
    out
}

/// Up to `n` edges from free states to a random offset of at most `span` rad per joint, the
/// kind of edge a planner's extension step checks. Half start near contact.
pub fn short_edges(checker: &Checker, n: usize, span: f64, seed: u64) -> Vec<(Vec<f64>, Vec<f64>)> {
    let reference = checker.reference();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed ^ 0x5eed);
    let limits = checker.robot.limits();
    let mut starts: Vec<Vec<f64>> = near_contact_states(checker, n / 2 + 1, seed)
        .into_iter()
        .filter(|q| reference.is_valid(q))
        .collect();
    let mut tries = 0;
    while starts.len() < n && tries < 100 * n.max(10) {
        tries += 1;
        let q = uniform(checker, &mut rng);
        if reference.is_valid(&q) {
            starts.push(q);
        }
    }
    starts.truncate(n);
    starts
        .into_iter()
        .map(|a| {
            let b = a
                .iter()
                .zip(&limits)
                .map(|(v, &(lo, hi))| (v + rng.random_range(-span..span)).clamp(lo, hi))
                .collect();
            (a, b)
        })
        .collect()
}
