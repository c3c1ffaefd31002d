//! Joint space: distance, steering, uniform sampling in bounds. Every planner uses these, so
//! "range" and "distance" mean the same thing for all of them.

use rand::Rng;

pub type Config = Vec<f64>;

/// Euclidean joint-space distance.
pub fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// The point at most `range` from `from` towards `to` (`to` itself when closer).
pub fn steer(from: &[f64], to: &[f64], range: f64) -> Config {
    let d = distance(from, to);
    if d <= range {
        return to.to_vec();
    }
    let s = range / d;
    from.iter().zip(to).map(|(a, b)| a + (b - a) * s).collect()
}

/// [`steer`] into `out` (no allocation once `out` has grown).
pub fn steer_into(from: &[f64], to: &[f64], range: f64, out: &mut Config) {
    out.clear();
    let d = distance(from, to);
    if d <= range {
        out.extend_from_slice(to);
    } else {
        let s = range / d;
        out.extend(from.iter().zip(to).map(|(a, b)| a + (b - a) * s));
    }
}

/// [`sample`] into `out`.
pub fn sample_into<R: Rng>(bounds: &[(f64, f64)], rng: &mut R, out: &mut Config) {
    out.clear();
    out.extend(bounds.iter().map(|&(lo, hi)| {
        if hi > lo {
            rng.random_range(lo..=hi)
        } else {
            lo
        }
    }));
}

/// Uniform sample in an axis-aligned box.
pub fn sample<R: Rng>(bounds: &[(f64, f64)], rng: &mut R) -> Config {
    bounds
        .iter()
        .map(|&(lo, hi)| {
            if hi > lo {
                rng.random_range(lo..=hi)
            } else {
                lo
            }
        })
        .collect()
}

/// The box around `points` padded by `pad`, clipped to `limits`.
pub fn padded_box(points: &[Config], pad: f64, limits: &[(f64, f64)]) -> Vec<(f64, f64)> {
    (0..limits.len())
        .map(|i| {
            let lo = points.iter().map(|p| p[i]).fold(f64::INFINITY, f64::min) - pad;
            let hi = points
                .iter()
                .map(|p| p[i])
                .fold(f64::NEG_INFINITY, f64::max)
                + pad;
            (lo.max(limits[i].0), hi.min(limits[i].1))
        })
        .collect()
}

/// Sum of segment lengths.
pub fn path_length(path: &[Config]) -> f64 {
    path.windows(2).map(|w| distance(&w[0], &w[1])).sum()
}
